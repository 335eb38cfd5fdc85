lvi_add_gtest(lcmtypes_test SOURCES lcmtypes_test.cc LIBS lvi_lcmtypes lvi_channels)
lvi_add_gtest(wire_auth_test SOURCES wire_auth_test.cc LIBS lvi_wire_auth lvi_lcmtypes lvi_channels)

# Java (the lcm-spy types jar) decodes C++-encoded, signed messages of each type to the same
# values (tests/lcm/java_decode_test.sh; no network).
add_executable(lvi_encode_samples encode_samples.cc)
target_link_libraries(lvi_encode_samples PRIVATE lvi_wire_auth lvi_lcmtypes lvi_channels lvi_warnings)
add_test(NAME java_decode_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/java_decode_test.sh ${LVI_SOURCE_DIR}
                 $<TARGET_FILE:lvi_encode_samples> ${CMAKE_BINARY_DIR}/lcmtypes/lvi_lcmtypes.jar)
set_tests_properties(java_decode_test PROPERTIES TIMEOUT 120)
# lvi/wire_view.h: reasons in order and no allocation per message (malloc interposed).
lvi_add_alloc_gtest(wire_view_test SOURCES wire_view_test.cc LIBS lvi_wire_view lvi_lcmtypes)
