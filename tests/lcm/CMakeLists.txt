lvi_add_gtest(lcmtypes_test SOURCES lcmtypes_test.cc LIBS lvi_lcmtypes lvi_channels)
