# lvi_sim: controller core + Bullet plant core in one process (tools/lvi_sim/sim_runner.h).
# lvi_sim_core is the reusable closed loop (tests/integration links it).
if(NOT TARGET lvi_controller_lcm OR NOT TARGET lvi_plant_core)
  message(STATUS "tools/lvi_sim: controller or plant targets not defined; lvi_sim skipped")
  return()
endif()
add_library(lvi_sim_core sim_runner.cc)
target_include_directories(lvi_sim_core PUBLIC ${LVI_SOURCE_DIR})
# tools/logger is added after this folder; its targets are resolved at generate time.
target_link_libraries(lvi_sim_core
  PUBLIC lvi_control lvi_controller_lcm lvi_plant_core lvi_metrics lvi_logger_core
         lvi_lcmtypes lvi_channels PkgConfig::LCM nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE lvi_warnings)
# The memq transport needs the plant's LCM adapter and loops.
if(TARGET lvi_plant_lcm)
  target_link_libraries(lvi_sim_core PUBLIC lvi_plant_lcm)
  target_compile_definitions(lvi_sim_core PUBLIC LVI_SIM_HAVE_PLANT_LCM=1)
else()
  message(STATUS "tools/lvi_sim: lvi_plant_lcm not defined; the memq transport is disabled")
endif()

add_executable(lvi_sim lvi_sim.cc)
target_link_libraries(lvi_sim PRIVATE lvi_sim_core CLI11::CLI11 lvi_warnings)
target_compile_definitions(lvi_sim PRIVATE LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
