# Plant step time (median, p99) and lockstep closed-loop throughput over memq://; prints JSON.
add_executable(plant_bench plant_bench.cc)
target_link_libraries(plant_bench PRIVATE lvi_plant_lcm lvi_model nlohmann_json::nlohmann_json lvi_warnings)
target_compile_definitions(plant_bench PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
