# Tests for common/ (the fixed-memory histogram) and for its users' timing summaries; the
# operator-new counter (alloc_counter.cc) is shared with tests/tools.
lvi_add_gtest(histogram_test SOURCES histogram_test.cc alloc_counter.cc LIBS lvi_stats)
# RunMetrics' timing summary (lvi_logger, lvi_sim).
lvi_add_gtest(run_metrics_timing_test SOURCES run_metrics_timing_test.cc alloc_counter.cc LIBS lvi_metrics)
