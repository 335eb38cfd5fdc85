# Tests for common/: the fixed-memory histogram. Paths from CMAKE_CURRENT_LIST_DIR: this file is
# include()d by common/CMakeLists.txt unless tests/CMakeLists.txt adds it as a subdirectory.
if(TARGET lvi_stats)
  lvi_add_gtest(histogram_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/histogram_test.cc ${CMAKE_CURRENT_LIST_DIR}/alloc_counter.cc
    LIBS lvi_stats)
endif()
# The histogram's users: RunMetrics' timing summary (lvi_logger, lvi_sim).
if(TARGET lvi_metrics)
  lvi_add_gtest(run_metrics_timing_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/run_metrics_timing_test.cc ${CMAKE_CURRENT_LIST_DIR}/alloc_counter.cc
    LIBS lvi_metrics)
endif()
