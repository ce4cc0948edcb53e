# One Google Benchmark executable per bench_<module>.cpp; docs/benchmarks.md records their figures.
# bench_material calls the test UMATs (tests/umat), built here too when the tests are not.
if(NOT TARGET test_umats)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/umat ${CMAKE_BINARY_DIR}/tests/umat)
endif()
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mfsoil_all benchmark::benchmark benchmark::benchmark_main mfsoil_warnings)
endforeach()
mfsoil_build_paths(bench_material)
add_dependencies(bench_material test_umats)
# Not a benchmark: the linear stability of SPARC's step on a run's own cloud (docs/scenarios.md, "The
# spectrum of the step"), a program for developers beside the measurements.
add_executable(step_spectrum step_spectrum.cpp)
target_link_libraries(step_spectrum PRIVATE mfsoil_all fmt::fmt mfsoil_warnings)
# Not a benchmark either: the odd-even mode of the momentum balance's discretisations on a run's cloud,
# the composed, compact and staggered (stress at edge midpoints) forms (staggered_study.cpp).
add_executable(staggered_study staggered_study.cpp)
target_link_libraries(staggered_study PRIVATE mfsoil_all fmt::fmt mfsoil_warnings)
# Nor this: an axisymmetric finite-element reference for the triaxial test between rough plates, with the
# project's law and SPARC's step, to judge the meshfree balances against (fe_reference.cpp).
add_executable(fe_reference fe_reference.cpp)
target_link_libraries(fe_reference PRIVATE mfsoil_all fmt::fmt mfsoil_warnings)
if(MFSOIL_BUILD_TESTS)
  add_test(NAME Bench.FeReference
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_fe_reference.py $<TARGET_FILE:fe_reference>
                   $<TARGET_FILE:mfsoil> -v)
endif()
