find_package(benchmark 1.7 REQUIRED)

# sphereocc_add_benchmark(NAME source...): a Google Benchmark program named
# after its area, e.g. bench_geometry_erp.
function(sphereocc_add_benchmark name)
  get_filename_component(area "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  add_executable(bench_${area}_${name} ${ARGN})
  target_link_libraries(bench_${area}_${name} PRIVATE sphereocc_dev benchmark::benchmark)
endfunction()

sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})
