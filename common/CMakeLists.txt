# common/: small header-only pieces shared by the controller and the tools, with no dependency on
# either (the controller must not depend on tools/).

# lvi_stats: fixed-memory streaming statistics (common/stats/histogram.h).
add_library(lvi_stats INTERFACE)
target_include_directories(lvi_stats INTERFACE ${LVI_SOURCE_DIR})
target_compile_features(lvi_stats INTERFACE cxx_std_17)

# Its tests live in tests/common/ (added by tests/CMakeLists.txt).

# lvi_clock: the one set of clock helpers (common/clock/clock.h).
add_library(lvi_clock INTERFACE)
target_include_directories(lvi_clock INTERFACE ${LVI_SOURCE_DIR})

# lvi_cli: RunMain, the one mapping of parse errors and exceptions to exit codes (common/cli).
add_library(lvi_cli INTERFACE)
target_include_directories(lvi_cli INTERFACE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_cli INTERFACE CLI11::CLI11)

# lvi_toml: the one TOML reader of the configuration files (common/config/toml_reader.h): typed
# getters, unknown-key errors, one-line "<kind> <file>: key '<key>': <problem>" messages.
# Used by the scenario files (lvi_control) and lvi_plant's config (lvi_plant_config).
add_library(lvi_toml config/toml_reader.cc)
target_include_directories(lvi_toml PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_toml PUBLIC tomlplusplus::tomlplusplus PRIVATE lvi_warnings)

# lvi_paths: where the binaries find models/, scenarios/ and config/ (common/paths/paths.h):
# $LVI_DATA_DIR, else share/lvictl beside an ancestor of the executable's directory (installed:
# <prefix>/share/lvictl; build tree: the link <build>/share/lvictl made by the top CMakeLists.txt).
add_library(lvi_paths paths/paths.cc)
target_include_directories(lvi_paths PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_paths PRIVATE lvi_warnings)

# lvi_transport: LCM's udpm wire format on one socket read by the caller's thread
# (common/transport/udpm_bus.h): no receive thread, no per-channel state, fragments refused,
# bound to the group on one interface. lvi_controller, lvi_plant and lvi_logger use it for udpm://.
add_library(lvi_transport transport/udpm_bus.cc)
target_include_directories(lvi_transport PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_transport PUBLIC lvi_clock PRIVATE lvi_warnings)

# lvi_loop_timing: the loop's hop breakdown from the messages' timing stamps
# (transport/loop_timing.h). Pure: no clock, no socket; lvi_controller's and lvi_logger's summaries.
add_library(lvi_loop_timing transport/loop_timing.cc)
target_include_directories(lvi_loop_timing PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_loop_timing PUBLIC lvi_stats PRIVATE lvi_warnings)
