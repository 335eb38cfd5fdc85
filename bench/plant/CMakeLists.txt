# Plant step time (median, p99) and lockstep closed-loop throughput over memq://; prints JSON.
add_executable(plant_bench plant_bench.cc)
target_link_libraries(plant_bench PRIVATE lvi_plant_lcm lvi_model nlohmann_json::nlohmann_json lvi_warnings)
target_compile_definitions(plant_bench PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")

# Safe stop after a controller kill at the highest joint speed (in process; prints the table of
# docs/PLANT.md "Safe stop").
add_executable(safe_stop_bench safe_stop_bench.cc)
target_link_libraries(safe_stop_bench PRIVATE lvi_control lvi_plant_core lvi_model CLI11::CLI11
                      nlohmann_json::nlohmann_json lvi_warnings)
target_compile_definitions(safe_stop_bench PRIVATE LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")

# The same stop measured from a real-time run's LCM event log (plant states only).
add_executable(stop_from_log stop_from_log.cc)
target_link_libraries(stop_from_log PRIVATE lvi_model lvi_lcmtypes lvi_channels PkgConfig::LCM CLI11::CLI11
                      lvi_warnings)
target_compile_definitions(stop_from_log PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
