# Tests for tools/: the run-metrics core, the logger adapter, and the scripts.
if(TARGET lvi_metrics)
  lvi_add_gtest(run_metrics_test SOURCES run_metrics_test.cc alloc_counter.cc LIBS lvi_metrics)
endif()
if(TARGET lvi_logger_core)
  lvi_add_gtest(logger_test SOURCES logger_test.cc LIBS lvi_logger_core)
endif()
