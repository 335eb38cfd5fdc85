# Plant: Bullet physics core (pure), LCM adapter and loops, and the lvi_plant binary.

# Pure core: no LCM, no clock.
add_library(lvi_plant_core bullet_plant.cc command_filter.cc safe_stop.cc)
target_include_directories(lvi_plant_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_core
  PUBLIC lvi_model lvi_message_views Eigen3::Eigen
  PRIVATE lvi::bullet lvi_warnings)

# LCM adapter (message translation, checks) and the lockstep / real-time loops.
add_library(lvi_plant_lcm plant_lcm.cc plant_loop.cc)
target_include_directories(lvi_plant_lcm PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_lcm
  PUBLIC lvi_plant_core lvi_lcmtypes lvi_channels lvi_wire_auth lvi_wire_view lvi_transport PkgConfig::LCM
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads lvi_warnings)

# Configuration (TOML file + flags).
add_library(lvi_plant_config plant_config.cc)
target_include_directories(lvi_plant_config PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_config
  PUBLIC lvi_plant_lcm
  PRIVATE lvi_toml lvi_paths lvi_cli CLI11::CLI11 lvi_warnings)

add_executable(lvi_plant plant_main.cc)
target_link_libraries(lvi_plant PRIVATE lvi_plant_config lvi_plant_lcm CLI11::CLI11 lvi_warnings)
