# Scripted fault tests: tools/fault/fault_run.sh runs the three processes in real time inside a
# network namespace it creates (LABEL netns: root), check_fault.py asserts on the logger's
# summary, the plant's counters and the fault analysis of the event log. Real-time runs share
# the CPU badly: they hold one resource lock (lvi_realtime) so ctest -j never runs two at once.
# They run their processes SCHED_FIFO (as root, as in CI), so a unit test or a build beside them
# on the other core takes only what they leave: they do not need the machine to themselves
# (RUN_SERIAL made them the suite's serial tail, about 200 s of a fresh-clone run).
set(_ft ${CMAKE_CURRENT_SOURCE_DIR}/fault_test.sh)
function(lvi_fault_test name fault)
  add_test(NAME ${name} COMMAND ${_ft} ${fault} ${CMAKE_BINARY_DIR} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS "netns;fault" TIMEOUT 180 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK lvi_realtime)
endfunction()

lvi_fault_test(fault_kill_controller kill-controller)
lvi_fault_test(fault_kill_plant kill-plant)
# Replays by a recorder without the key (docs/SECURITY.md, "Sessions and freshness"): the killed
# controller restarts with --resume while this run's states seq 0 and 300 are replayed at 20
# copies per ms; then that run's recording, with its key, is replayed at a fresh start.
set(_replay_short --scenario ${CMAKE_CURRENT_SOURCE_DIR}/short_paper.toml --kill-at 2 --restart-after 0.5)
lvi_fault_test(fault_replay_resume replay-resume ${_replay_short})
set_tests_properties(fault_replay_resume PROPERTIES FIXTURES_SETUP replay_recording)
lvi_fault_test(fault_replay_run replay-run --scenario ${CMAKE_CURRENT_SOURCE_DIR}/short_paper.toml
               --replay-log ${CMAKE_BINARY_DIR}/fault/replay-resume/events.lcmlog
               --key-file ${CMAKE_BINARY_DIR}/fault/replay-resume/lvi.key)
set_tests_properties(fault_replay_run PROPERTIES FIXTURES_REQUIRED replay_recording)
# Where the fault is the point and not the line (message loss, an impostor, bad messages), the
# run uses the paper's task shortened to 6 s (short_paper.toml; tools/test.sh time). The kill
# faults keep the paper's 10 s line: the restarted controller resumes what is left of it.
set(_short --scenario ${CMAKE_CURRENT_SOURCE_DIR}/short_paper.toml)
lvi_fault_test(fault_drop_1pct drop --drop 0.01 --seed 11 ${_short})
set_tests_properties(fault_drop_1pct PROPERTIES ENVIRONMENT LVI_FAULT_SUFFIX=_1pct)
lvi_fault_test(fault_drop_5pct drop --drop 0.05 --seed 12 ${_short})
set_tests_properties(fault_drop_5pct PROPERTIES ENVIRONMENT LVI_FAULT_SUFFIX=_5pct)
lvi_fault_test(fault_impostor impostor ${_short})
lvi_fault_test(fault_bad_commands bad-commands ${_short})
lvi_fault_test(fault_bad_states bad-states ${_short})
lvi_fault_test(fault_past_limit past-limit)
# Authentication (docs/SECURITY.md): a keyless hostile publisher for 5 s of the run (the plant's,
# controller's and logger's accounting checked in detail); and tools/launch.sh, as a user runs
# it, with a hostile publisher and a second controller started by mistake with --insecure.
lvi_fault_test(fault_hostile hostile)
add_test(NAME fault_launch_hostile COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launch_hostile_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_launch_hostile PROPERTIES LABELS "netns;fault" TIMEOUT 120 RESOURCE_LOCK lvi_realtime)

# Controller and plant on two "hosts": two namespaces joined by a veth pair, in real time, on the
# short line (the transport is the point; fault_twohost_same runs the full paper line in lockstep).
add_test(NAME fault_twohost COMMAND ${LVI_SOURCE_DIR}/tools/fault/twohost.sh --build ${CMAKE_BINARY_DIR}
         --out ${CMAKE_BINARY_DIR}/fault/twohost --check ${_short})
set_tests_properties(fault_twohost PROPERTIES LABELS "netns;fault" TIMEOUT 180 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK lvi_realtime)

# A controller with another key than the plant's: exit 2, one line (docs/SECURITY.md).
add_test(NAME fault_wrong_key COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/wrong_key_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_wrong_key PROPERTIES LABELS "netns;fault" TIMEOUT 60)

# Malformed scenario / config / URDF files and flags: one line on stderr, exit status 2, for
# every binary. No network (LCM_DEFAULT_URL=memq:// in case a binary got as far as LCM).
# Key files as secrets: FIFO, symlink, other owner, group/world access, writable folder.
add_test(NAME fault_key_files COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/key_files_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_key_files PROPERTIES LABELS fault TIMEOUT 120 SKIP_RETURN_CODE 77
                     ENVIRONMENT LCM_DEFAULT_URL=memq://)
add_test(NAME fault_bad_files COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_files_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_bad_files PROPERTIES LABELS fault TIMEOUT 120 ENVIRONMENT LCM_DEFAULT_URL=memq://)

# Lying length fields against the plant's command adapter (memq://, no network).
lvi_add_gtest(fault_lcm_length_test SOURCES lcm_length_test.cc LIBS lvi_plant_lcm lvi_model)
# Keeps -O3: the file replaces operator new next to its malloc/free, which GCC 12 flags at -O1
# (-Wmismatched-new-delete); the file is being changed for the LCM message MAC, so not edited here.
target_compile_options(fault_lcm_length_test PRIVATE $<$<CONFIG:Release>:-O3>)

# Two hosts (lockstep) give bit-identical results to one host (launch.sh --netns).
add_test(NAME fault_twohost_same COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/twohost_same_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_twohost_same PROPERTIES LABELS "netns;fault" TIMEOUT 300 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK lvi_realtime)

# Issue 22: ten streamed targets with lvi_target --wait against launch.sh in real time, and two
# hostile ones (another key, an unknown frame).
add_test(NAME fault_targets_netns COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/targets_netns_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fault_targets_netns PROPERTIES LABELS "netns;fault" TIMEOUT 120 RESOURCE_LOCK lvi_realtime)
# Keyless attacks at the transport (docs/SECURITY.md, "Transport-level defences"): fragment
# pairs claiming 200 MB, 65 KB and small-junk floods and 200 000 channel names during a real-time
# run (against two clean runs of the same script: the noise), and unicast to the LCM port from
# another namespace over a veth pair. --full variant (one million names): tools/test.sh --full.
add_test(NAME fault_wire_attack COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/wire_attack_test.sh realtime ${CMAKE_BINARY_DIR})
set_tests_properties(fault_wire_attack PROPERTIES LABELS "netns;fault" TIMEOUT 240 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
add_test(NAME fault_wire_unicast COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/wire_attack_test.sh unicast ${CMAKE_BINARY_DIR})
set_tests_properties(fault_wire_unicast PROPERTIES LABELS "netns;fault" TIMEOUT 60 SKIP_RETURN_CODE 77)
