# UMATs written for mfsoil's tests and benchmarks (docs/materials.md, "UMAT"), as shared libraries in
# ${MFSOIL_UMAT_DIR}: Fortran (gfortran) and C, built as Abaqus users build theirs.
enable_language(C Fortran)
set(MFSOIL_UMAT_DIR ${CMAKE_BINARY_DIR}/umat CACHE INTERNAL "the test UMATs")
set(umat_libraries "")
function(test_umat name)
  cmake_parse_arguments(U "" "" "SOURCES;DEFINITIONS" ${ARGN})
  add_library(umat_${name} MODULE ${U_SOURCES})
  set_target_properties(umat_${name} PROPERTIES OUTPUT_NAME ${name} PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${MFSOIL_UMAT_DIR}
                        Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/modules_${name})
  target_compile_definitions(umat_${name} PRIVATE ${U_DEFINITIONS})
  target_compile_options(umat_${name} PRIVATE $<$<COMPILE_LANGUAGE:Fortran>:-O2 -Wall> $<$<COMPILE_LANGUAGE:C>:-O2 -Wall -Wextra>)
  # Built as a user builds a UMAT, also in the sanitizer build: a sanitizer's own report of the UMATs'
  # deliberate faults (the null pointer of MISBEHAVE_CRASH) would replace the crash the tests expect.
  target_compile_options(umat_${name} PRIVATE -fno-sanitize=all)
  target_link_options(umat_${name} PRIVATE -fno-sanitize=all)
  set(umat_libraries ${umat_libraries} umat_${name} PARENT_SCOPE)
endfunction()
test_umat(linear_elastic_f SOURCES linear_elastic.f90)
test_umat(linear_elastic_c SOURCES linear_elastic.c)
test_umat(barodesy_f SOURCES barodesy.f90)
test_umat(nan_c SOURCES misbehaving.c DEFINITIONS MISBEHAVE_NAN)
test_umat(pnewdt_c SOURCES misbehaving.c DEFINITIONS MISBEHAVE_PNEWDT)
test_umat(crash_c SOURCES misbehaving.c DEFINITIONS MISBEHAVE_CRASH)
test_umat(exit_c SOURCES misbehaving.c DEFINITIONS MISBEHAVE_EXIT)
test_umat(no_umat_c SOURCES misbehaving.c DEFINITIONS MISBEHAVE_NO_UMAT)
test_umat(echo_c SOURCES echo.c)
target_link_libraries(umat_nan_c PRIVATE m)
add_custom_target(test_umats DEPENDS ${umat_libraries})
