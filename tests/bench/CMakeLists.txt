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

# scripts/bench_summary.py (the target lines of `make bench`) on a hand-written sample JSON.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME bench_summary_on_sample_json
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/summary/test_bench_summary.py
            ${CMAKE_SOURCE_DIR}/scripts/bench_summary.py)
endif()

# spm_peers: the problems of `make bench-peers` (tests/bench/peers/), exported for GNU Octave and
# solved in C++ in the same run. Not part of ctest (the Octave side needs octave-control).
add_executable(spm_peers ${CMAKE_CURRENT_SOURCE_DIR}/peers/spm_peers.cpp)
target_link_libraries(spm_peers PRIVATE spm_plants spm_design spm_sim)
target_include_directories(spm_peers PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
target_compile_definitions(spm_peers PRIVATE SPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
