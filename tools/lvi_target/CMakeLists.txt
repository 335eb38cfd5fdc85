# lvi_target: publishes task_target_t messages to a running controller ([targets] scenarios).
add_executable(lvi_target lvi_target_main.cc)
target_link_libraries(lvi_target PRIVATE lvi_sim_core lvi_wire_view lvi_lcmtypes lvi_channels
  PkgConfig::LCM CLI11::CLI11 lvi_warnings)
target_link_libraries(lvi_target PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
