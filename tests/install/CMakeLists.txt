# cmake --install and the exported package: install into a temporary prefix, move it, run the
# installed binaries and build a consumer project against find_package(lvictl).
# Needs the whole build (every installed target) first, as tools/test.sh does.
add_test(NAME install_consumer_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR})
set_tests_properties(install_consumer_test PROPERTIES TIMEOUT 300 LABELS install)
# The installed launch.sh finds the installed binaries (PREFIX/bin) and runs a short lockstep
# task in its own network namespace (root; skipped otherwise).
add_test(NAME install_launch_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR} launch)
set_tests_properties(install_launch_netns_test PROPERTIES
  TIMEOUT 120 LABELS "install;netns" SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
