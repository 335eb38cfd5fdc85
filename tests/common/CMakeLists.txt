# Tests for common/: the fixed-memory histogram.
if(TARGET lvi_stats)
  lvi_add_gtest(histogram_test SOURCES histogram_test.cc alloc_counter.cc LIBS lvi_stats)
endif()
