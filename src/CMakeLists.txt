# The framework's modules, each after those it builds on.
set(framework tensor material element wmls cloud io solve scenario)
foreach(module ${framework})
  add_subdirectory(${module})
endforeach()
# The time-step schemes (mfsoil_scheme): every other folder, found here so that a new scheme is a new
# folder and nothing else. They build on the framework and on nothing of one another.
file(GLOB folders LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(folder ${folders})
  get_filename_component(module ${folder} NAME)
  if(IS_DIRECTORY ${folder} AND EXISTS ${folder}/CMakeLists.txt AND NOT module IN_LIST framework
     AND NOT module STREQUAL "app")
    add_subdirectory(${module})
  endif()
endforeach()

# Everything, for the command-line program and the benchmarks.
add_library(mfsoil_all INTERFACE)
get_property(modules GLOBAL PROPERTY MFSOIL_MODULES)
target_link_libraries(mfsoil_all INTERFACE ${modules})

add_subdirectory(app)
