lvi_add_gtest(lcmtypes_test SOURCES lcmtypes_test.cc LIBS lvi_lcmtypes lvi_channels)
lvi_add_gtest(wire_auth_test SOURCES wire_auth_test.cc LIBS lvi_wire_auth lvi_lcmtypes)
