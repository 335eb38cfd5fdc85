# lvi_fault: fault injector and fault-log analyser; the hostile generator is sim/ (lvi_fault_hostile).
add_executable(lvi_fault lvi_fault.cc)
target_link_libraries(lvi_fault PRIVATE lvi_fault_hostile lvi_control lvi_model lvi_lcmtypes lvi_channels lvi_wire_auth PkgConfig::LCM
  CLI11::CLI11 nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus lvi_warnings)
target_link_libraries(lvi_fault PRIVATE lvi_paths)
