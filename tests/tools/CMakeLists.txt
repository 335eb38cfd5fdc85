# Tests for tools/: the run-metrics core, the logger adapter, and the scripts.
lvi_add_gtest(run_metrics_test SOURCES run_metrics_test.cc ${LVI_SOURCE_DIR}/tests/common/alloc_counter.cc LIBS lvi_metrics lvi_wire_view)
lvi_add_gtest(logger_test SOURCES logger_test.cc LIBS lvi_logger_core lvi_model)
# Issue 15: zero allocations per message on the logger's path (malloc interposed).
lvi_add_alloc_gtest(logger_alloc_test SOURCES logger_alloc_test.cc LIBS lvi_logger_core)

# Stand-in plant/controller for the script tests.
add_executable(lvi_fake_peer fake_peer.cc)
target_link_libraries(lvi_fake_peer PRIVATE lvi_lcmtypes lvi_channels lvi_wire_auth CLI11::CLI11 lvi_warnings)
target_include_directories(lvi_fake_peer PRIVATE ${LVI_SOURCE_DIR})

add_test(NAME scripts_usage_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts_usage_test.sh ${LVI_SOURCE_DIR} $<TARGET_FILE:lvi_logger>)
set_tests_properties(scripts_usage_test PROPERTIES TIMEOUT 60)

# Multicast: runs only inside namespaces that launch.sh creates (needs root).
add_test(NAME launch_fake_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launch_fake_test.sh ${LVI_SOURCE_DIR}
                 $<TARGET_FILE:lvi_logger> $<TARGET_FILE:lvi_fake_peer> $<TARGET_FILE:lvi_keygen>
                 $<TARGET_FILE:lvi_sim>)
# Both this test and spy_netns_test run lvi_fake_peer, and this one checks that no fake peer is
# left afterwards: they must not run at the same time.
set_tests_properties(launch_fake_netns_test PROPERTIES LABELS netns TIMEOUT 240 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK lvi_fake_peer)

# lcm-spy with the types jar, headless (Xvfb), inside a namespace.
add_test(NAME spy_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                 $<TARGET_FILE:lvi_fake_peer>)
set_tests_properties(spy_netns_test PROPERTIES LABELS netns TIMEOUT 60 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK lvi_fake_peer)

# The paper's task end to end with the real plant and controller (skips until they are built).
add_test(NAME launch_paper_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launch_paper_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(launch_paper_netns_test PROPERTIES LABELS netns TIMEOUT 330 SKIP_RETURN_CODE 77)

# lcm-logplayer plays a recorded run's event log into a fresh lvi_logger with the same summary.
add_test(NAME logplayer_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logplayer_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(logplayer_netns_test PROPERTIES LABELS netns TIMEOUT 120)

# Issue 15: a lockstep 3-process run's event log replayed into a fresh Controller, bit-identical
# torques (tests/tools/replay_netns_test.sh; needs root for the namespace).
add_executable(lvi_replay_check replay_check.cc)
target_include_directories(lvi_replay_check PRIVATE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_replay_check PRIVATE lvi_control lvi_wire_view lvi_lcmtypes lvi_channels
  PkgConfig::LCM CLI11::CLI11 lvi_warnings)
add_test(NAME replay_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_netns_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                 $<TARGET_FILE:lvi_replay_check>)
set_tests_properties(replay_netns_test PROPERTIES LABELS netns TIMEOUT 180 RESOURCE_LOCK lvi_realtime)

# docs/YOUR_ARM.md's fenced sh blocks run as written (lvi_model, lvi_sim, launch.sh --netns).
add_test(NAME your_arm_doc_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/your_arm_doc_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(your_arm_doc_netns_test PROPERTIES LABELS netns TIMEOUT 300 RESOURCE_LOCK lvi_doc_pages)
# docs/GUIDE.md's fenced sh blocks run as written (lvi_sim, launch.sh --netns lockstep).
add_test(NAME guide_doc_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/your_arm_doc_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR} GUIDE.md 1)
set_tests_properties(guide_doc_netns_test PROPERTIES LABELS netns TIMEOUT 120 RESOURCE_LOCK lvi_doc_pages)

# README's first command: tools/demo.sh's run stage on this tree, its printed summary against the
# paper's bounds (tests/tools/demo_test.sh; needs root for launch.sh --netns).
add_test(NAME demo_netns_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${LVI_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(demo_netns_test PROPERTIES LABELS netns TIMEOUT 150 RESOURCE_LOCK lvi_realtime)
target_link_libraries(lvi_replay_check PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
