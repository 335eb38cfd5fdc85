# lvi_sim_core: controller core + Bullet plant core in one process, directly or over memq://
# (sim_runner.h); lvi_sim (tools/lvi_sim) and tests/integration link it.
add_library(lvi_sim_core sim_runner.cc targets_file.cc)
target_include_directories(lvi_sim_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_sim_core
  PUBLIC lvi_control lvi_controller_lcm lvi_plant_core lvi_plant_lcm lvi_metrics lvi_logger_core
         lvi_lcmtypes lvi_channels PkgConfig::LCM nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE lvi_warnings)

# lvi_fault_hostile: the hostile-traffic generator (lvi_fault hostile, tests/integration).
add_library(lvi_fault_hostile STATIC hostile.cc)
target_include_directories(lvi_fault_hostile PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fault_hostile PUBLIC lvi_lcmtypes lvi_channels PkgConfig::LCM
  PRIVATE nlohmann_json::nlohmann_json lvi_warnings)
