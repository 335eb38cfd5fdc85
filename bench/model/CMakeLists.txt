add_executable(bench_model bench_model.cc)
target_link_libraries(bench_model PRIVATE lvi_model benchmark::benchmark lvi_warnings)
target_compile_definitions(bench_model PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
