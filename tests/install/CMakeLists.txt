# cmake --install and the exported package: install into a temporary prefix, move it, run the
# installed binaries and build a consumer project against find_package(lvictl).
# Needs the whole build (every installed target) first, as tools/test.sh does.
add_test(NAME install_consumer_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR})
set_tests_properties(install_consumer_test PROPERTIES TIMEOUT 300 LABELS install
                     FIXTURES_SETUP lvi_install_prefix)
# examples/ built out of tree against that installed prefix (kept in <build>/install_test), and
# examples/embed_step: Controller::Step in a libfranka-style callback completes the paper task
# within 1e-4 m with no allocation in the callback (docs/HARDWARE.md).
add_test(NAME install_examples_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR} examples)
set_tests_properties(install_examples_test PROPERTIES TIMEOUT 300 LABELS install
                     FIXTURES_REQUIRED lvi_install_prefix FIXTURES_SETUP lvi_examples)
# examples/bridge as lvi_controller's plant in a network namespace: a short task, forged commands
# dropped, the watchdog's controlled stop when the controller is killed (root; skipped otherwise).
add_test(NAME example_bridge_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bridge_netns_test.sh ${CMAKE_BINARY_DIR}/install_test/examples
                 ${CMAKE_BINARY_DIR}/install_test/prefix)
set_tests_properties(example_bridge_netns_test PROPERTIES TIMEOUT 120 LABELS "install;netns"
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK lvi_realtime
                     FIXTURES_REQUIRED "lvi_install_prefix;lvi_examples")
# The installed launch.sh finds the installed binaries (PREFIX/bin) and runs a short lockstep
# task in its own network namespace (root; skipped otherwise).
add_test(NAME install_launch_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR} launch)
set_tests_properties(install_launch_netns_test PROPERTIES
  TIMEOUT 120 LABELS "install;netns" SKIP_RETURN_CODE 77 RESOURCE_LOCK lvi_realtime)
