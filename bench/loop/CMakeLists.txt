# Controller tick compute time (one Step per scheme). Run:
#   build/bench/loop/bench_controller_step --benchmark_repetitions=5 --benchmark_format=json
add_executable(bench_controller_step controller_step_bench.cc)
target_compile_definitions(bench_controller_step PRIVATE LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
target_link_libraries(bench_controller_step PRIVATE lvi_control benchmark::benchmark lvi_warnings)

# Issue 22: a streamed target's cost on the tick (receive, and Step with a replan vs without).
#   build/bench/loop/bench_targets --benchmark_repetitions=5
add_executable(bench_targets target_bench.cc)
target_compile_definitions(bench_targets PRIVATE LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
target_link_libraries(bench_targets PRIVATE lvi_controller_lcm benchmark::benchmark lvi_warnings)
