# lvi_metrics: the pure run-metrics core (no LCM, no clock), shared with lvi_sim.
add_library(lvi_metrics run_metrics.cc)
target_include_directories(lvi_metrics PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_metrics PUBLIC nlohmann_json::nlohmann_json lvi_stats PRIVATE lvi_warnings)

# lvi_logger_core: LCM subscription, event log, CSV (the adapter around lvi_metrics).
add_library(lvi_logger_core logger.cc views.cc)
target_include_directories(lvi_logger_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_logger_core PUBLIC lvi_metrics lvi_lcmtypes lvi_channels lvi_wire_auth PRIVATE lvi_warnings)

# lvi_logger: the binary (clock, signals, flags).
add_executable(lvi_logger logger_main.cc)
target_link_libraries(lvi_logger PRIVATE lvi_logger_core lvi_model CLI11::CLI11 lvi_warnings)
target_compile_definitions(lvi_logger PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
