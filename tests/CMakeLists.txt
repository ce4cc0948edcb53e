# Tests built with the sanitizers know it (MFSOIL_SANITIZE): the long lab runs take coarser settings
# there (tests/sanitizer_scale.hpp) and the few tests that cannot run under them are left out.
if(MFSOIL_SANITIZE)
  add_compile_definitions(MFSOIL_SANITIZE)
endif()
# The UMATs of the material, element and command-line tests (umat/CMakeLists.txt), found by those tests
# in MFSOIL_UMAT_DIR.
add_subdirectory(umat)
add_subdirectory(tensor)
add_subdirectory(material)
add_subdirectory(element)
add_subdirectory(wmls)
add_subdirectory(cloud)
add_subdirectory(io)
add_subdirectory(solve)
add_subdirectory(scenario)
add_subdirectory(sparc)
add_subdirectory(fpm)
add_subdirectory(app)
foreach(t test_material test_element test_app)
  if(TARGET ${t})
    add_dependencies(${t} test_umats)
  endif()
endforeach()
