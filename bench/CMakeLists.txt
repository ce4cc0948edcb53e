# One Google Benchmark executable per bench_<module>.cpp; docs/benchmarks.md records their figures.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mfsoil_all benchmark::benchmark benchmark::benchmark_main mfsoil_warnings)
endforeach()
