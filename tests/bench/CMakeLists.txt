# Benchmarks (Google Benchmark): `make bench`. Not part of ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(bench_sources)
  add_executable(spm_bench ${bench_sources})
  target_link_libraries(spm_bench PRIVATE benchmark::benchmark benchmark::benchmark_main
    spm_plants spm_design spm_ident spm_sim spm_pipeline)
  target_include_directories(spm_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
  target_compile_definitions(spm_bench PRIVATE SPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SPM_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
endif()
