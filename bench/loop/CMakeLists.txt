# Controller tick compute time (one Step per scheme). Run:
#   build/bench/loop/bench_controller_step --benchmark_repetitions=5 --benchmark_format=json
add_executable(bench_controller_step controller_step_bench.cc)
target_compile_definitions(bench_controller_step PRIVATE LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
target_link_libraries(bench_controller_step PRIVATE lvi_control benchmark::benchmark lvi_warnings)
