# lvi_controller: the controller process (clock and transport around the pure core).
add_library(lvi_control_loop control_loop.cc node_transport.cc tick_warmer.cc)
target_include_directories(lvi_control_loop PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_control_loop
  PUBLIC lvi_controller_lcm lvi_channels lvi_wire_auth lvi_transport lvi_loop_timing
  PRIVATE lvi_stats nlohmann_json::nlohmann_json Threads::Threads lvi_warnings)

add_executable(lvi_controller controller_main.cc)
target_link_libraries(lvi_controller PRIVATE lvi_control_loop CLI11::CLI11 lvi_warnings)
