# Tests for common/ (the fixed-memory histogram) and for its users' timing summaries; the
# heap counters are shared: malloc_counter.cc (malloc level) here and in the allocation tests,
# alloc_counter.cc (operator new only) in tests/tools.
lvi_add_gtest(histogram_test SOURCES histogram_test.cc malloc_counter.cc LIBS lvi_stats)
# RunMetrics' timing summary (lvi_logger, lvi_sim).
lvi_add_gtest(run_metrics_timing_test SOURCES run_metrics_timing_test.cc malloc_counter.cc LIBS lvi_metrics)
# The one TOML reader (common/config) and the data-directory lookup (common/paths).
lvi_add_gtest(toml_reader_test SOURCES toml_reader_test.cc LIBS lvi_toml)
lvi_add_gtest(paths_test SOURCES paths_test.cc LIBS lvi_paths)
# The udpm transport's URL (common/transport/udpm_bus.h): options honoured or refused.
lvi_add_gtest(udpm_url_test SOURCES udpm_url_test.cc LIBS lvi_transport)
# The loops' page-fault count (common/loop/memory_lock.h) against pages the test faults in itself.
lvi_add_gtest(memory_lock_test SOURCES memory_lock_test.cc)
target_include_directories(memory_lock_test PRIVATE ${LVI_SOURCE_DIR})
# The CPU-latency request (common/loop/cpu_latency.h): the bytes written, the fd held and closed,
# the kernel's effective value while held.
lvi_add_gtest(cpu_latency_test SOURCES cpu_latency_test.cc)
target_include_directories(cpu_latency_test PRIVATE ${LVI_SOURCE_DIR})
# The loop's hop breakdown (common/transport/loop_timing.h): hops, sums, pairing, bad stamps.
lvi_add_gtest(loop_timing_test SOURCES loop_timing_test.cc LIBS lvi_loop_timing)
# split=1 (one port per direction) over real multicast: its own network namespace, so one ctest
# test runs the whole binary (not gtest_discover_tests, whose tests would run outside it).
add_executable(udpm_split_test udpm_split_test.cc)
target_link_libraries(udpm_split_test PRIVATE lvi_transport GTest::gtest GTest::gtest_main lvi_warnings)
add_test(NAME udpm_split_netns
  COMMAND "${LVI_SOURCE_DIR}/tools/netns.sh" run -- $<TARGET_FILE:udpm_split_test>)
set_tests_properties(udpm_split_netns PROPERTIES LABELS netns TIMEOUT 60)
