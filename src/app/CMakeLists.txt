file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(mfsoil ${app_sources})
target_link_libraries(mfsoil PRIVATE mfsoil_all CLI11::CLI11 fmt::fmt mfsoil_warnings)
