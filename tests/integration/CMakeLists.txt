# Integration tests: the closed loop in one process (lvi_sim_core), deterministic replay,
# the memq:// lockstep path through the real adapters, the lvi_sim CLI, and (label "netns",
# root) tools/launch.sh over multicast in a network namespace.
lvi_add_gtest(integration_sim_replay_test SOURCES sim_replay_test.cc LIBS lvi_sim_core)
lvi_add_alloc_gtest(integration_sim_alloc_test SOURCES sim_alloc_test.cc LIBS lvi_sim_core)
lvi_add_gtest(integration_closed_loop_memq_test SOURCES closed_loop_memq_test.cc LIBS lvi_sim_core)
# Hostile traffic without the key against the real plant loop and a keyed controller (memq://).
lvi_add_gtest(integration_auth_memq_test SOURCES auth_memq_test.cc
              LIBS lvi_plant_lcm lvi_controller_lcm lvi_fault_hostile)

lvi_add_gtest(integration_lvi_sim_cli_test SOURCES lvi_sim_cli_test.cc LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(integration_lvi_sim_cli_test PRIVATE LVI_SIM_BIN="$<TARGET_FILE:lvi_sim>")
add_dependencies(integration_lvi_sim_cli_test lvi_sim)

# Not through lvi_add_gtest: it needs the "netns" label.
add_executable(integration_launch_netns_test launch_netns_test.cc)
target_link_libraries(integration_launch_netns_test PRIVATE
  lvi_sim_core nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main lvi_warnings)
target_compile_definitions(integration_launch_netns_test PRIVATE
  LVI_SOURCE_DIR="${LVI_SOURCE_DIR}" LVI_BINARY_DIR="${CMAKE_BINARY_DIR}")
foreach(bin lvi_logger lvi_plant lvi_controller)
  add_dependencies(integration_launch_netns_test ${bin})
endforeach()
gtest_discover_tests(integration_launch_netns_test DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS netns)
