# cmake --install and the exported package: install into a temporary prefix, move it, run the
# installed binaries and build a consumer project against find_package(lvictl).
# Needs the whole build (every installed target) first, as tools/test.sh does.
add_test(NAME install_consumer_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${LVI_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_GENERATOR})
set_tests_properties(install_consumer_test PROPERTIES TIMEOUT 300 LABELS install)
