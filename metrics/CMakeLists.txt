# lvi_metrics: the pure run-metrics core (no LCM, no clock), shared by the logger and lvi_sim.
add_library(lvi_metrics run_metrics.cc)
target_include_directories(lvi_metrics PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_metrics PUBLIC nlohmann_json::nlohmann_json lvi_stats lvi_message_views lvi_loop_timing PRIVATE lvi_warnings)

# lvi_logger_core: LCM subscription, event log, CSV (the adapter around lvi_metrics).
add_library(lvi_logger_core logger.cc)
target_include_directories(lvi_logger_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_logger_core PUBLIC lvi_metrics lvi_lcmtypes lvi_channels lvi_wire_auth lvi_wire_view PRIVATE lvi_warnings)
