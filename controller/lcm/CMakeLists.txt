# lvi_controller_lcm: translates between the controller core's structs and the LCM messages.
add_library(lvi_controller_lcm controller_lcm.cc)
target_include_directories(lvi_controller_lcm PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_controller_lcm
  PUBLIC lvi_control lvi_lcmtypes
  PRIVATE lvi_warnings)
