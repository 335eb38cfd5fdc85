# Plant: the robot side's rules (pure), its LCM endpoint, the Bullet physics core and loops, and
# the lvi_plant binary. The first two are what any robot bridge reuses (installed as
# lvictl::lvi_robot_side, docs/HARDWARE.md): the rules live in one place for every robot.

# Robot-side rules, pure (no LCM, no clock, no Bullet): command filter + watchdog, controlled stop.
add_library(lvi_robot_core command_filter.cc safe_stop.cc)
target_include_directories(lvi_robot_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_robot_core
  PUBLIC lvi_model lvi_message_views Eigen3::Eigen
  PRIVATE lvi_warnings)

# Robot-side LCM endpoint (message checks, state filling, signing); no Bullet.
add_library(lvi_robot_side plant_lcm.cc)
target_include_directories(lvi_robot_side PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_robot_side
  PUBLIC lvi_robot_core lvi_lcmtypes lvi_channels lvi_wire_auth lvi_wire_view lvi_transport PkgConfig::LCM
  PRIVATE lvi_warnings)

# Pure core: the Bullet plant (no LCM, no clock).
add_library(lvi_plant_core bullet_plant.cc)
target_include_directories(lvi_plant_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_core
  PUBLIC lvi_robot_core lvi_model lvi_message_views Eigen3::Eigen
  PRIVATE lvi::bullet lvi_warnings)

# The lockstep / real-time loops of the Bullet plant.
add_library(lvi_plant_lcm plant_loop.cc)
target_include_directories(lvi_plant_lcm PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_lcm
  PUBLIC lvi_plant_core lvi_robot_side lvi_lcmtypes lvi_channels lvi_wire_auth lvi_wire_view lvi_transport PkgConfig::LCM
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads lvi_warnings)

# Configuration (TOML file + flags).
add_library(lvi_plant_config plant_config.cc)
target_include_directories(lvi_plant_config PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_config
  PUBLIC lvi_plant_lcm
  PRIVATE lvi_toml lvi_paths lvi_cli CLI11::CLI11 lvi_warnings)

add_executable(lvi_plant plant_main.cc)
target_link_libraries(lvi_plant PRIVATE lvi_plant_config lvi_plant_lcm CLI11::CLI11 lvi_warnings)
