# lvi_controller_lcm: translates between the controller core's structs and the LCM messages,
# and the ControllerNode (controller_node.h) every controller loop and lvi_sim use.
add_library(lvi_controller_lcm controller_lcm.cc controller_node.cc)
target_include_directories(lvi_controller_lcm PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_controller_lcm
  PUBLIC lvi_control lvi_lcmtypes lvi_channels lvi_wire_auth lvi_wire_view
  PRIVATE lvi_warnings)
