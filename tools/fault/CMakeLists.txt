# lvi_fault: fault injector and fault-log analyser, one file per subcommand (fault_common.* shared,
# lvi_fault.cc dispatches); the hostile generator is sim/ (lvi_fault_hostile).
add_executable(lvi_fault lvi_fault.cc fault_common.cc relay.cc impostor.cc bad_commands.cc
  bad_states.cc snapshot.cc resume_scenario.cc hostile_cmd.cc analyze.cc wire_attack.cc replay.cc)
target_include_directories(lvi_fault PRIVATE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fault PRIVATE lvi_fault_hostile lvi_control lvi_model lvi_lcmtypes lvi_channels
  lvi_wire_auth lvi_wire_view PkgConfig::LCM CLI11::CLI11 nlohmann_json::nlohmann_json
  tomlplusplus::tomlplusplus lvi_warnings)
target_link_libraries(lvi_fault PRIVATE lvi_paths lvi_transport)
target_link_libraries(lvi_fault PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
