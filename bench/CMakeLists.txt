# Benchmark drivers (bench/bench_analysis.sh). Added from the top-level CMakeLists.txt with
# add_subdirectory(bench).
add_executable(promanim_analysis_bench analysis_bench.cpp)
target_compile_options(promanim_analysis_bench PRIVATE ${PROMANIM_WARNINGS})
target_link_libraries(promanim_analysis_bench PRIVATE promanim_allocator promanim_core)
