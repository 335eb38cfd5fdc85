# Controller core, scenario files and the controller's LCM adapter.
lvi_add_gtest(control_task_test SOURCES task_test.cc LIBS lvi_control)
lvi_add_gtest(control_path_test SOURCES path_test.cc LIBS lvi_control)
lvi_add_gtest(control_scenario_test SOURCES scenario_test.cc LIBS lvi_control)
lvi_add_gtest(control_safety_test SOURCES safety_test.cc LIBS lvi_control)
lvi_add_gtest(control_soft_task_test SOURCES soft_task_test.cc LIBS lvi_control)
lvi_add_gtest(control_controller_test SOURCES controller_test.cc LIBS lvi_control)
lvi_add_alloc_gtest(control_alloc_test SOURCES controller_alloc_test.cc LIBS lvi_control)
lvi_add_gtest(control_lcm_test SOURCES controller_lcm_test.cc LIBS lvi_controller_lcm)
lvi_add_gtest(control_resume_test SOURCES resume_test.cc LIBS lvi_control)
lvi_add_alloc_gtest(control_solver_method_alloc_test SOURCES solver_method_alloc_test.cc LIBS lvi_control)

# Closed loop through LCM with the Bullet plant (lockstep, UDP multicast inside a private
# network namespace; needs root). One scheme, at velocity level (the launch.sh lockstep runs in
# integration_launch_netns_test and fault_twohost_same use MTN and MAN): the transport does not
# depend on the scheme, and every scheme already runs through the real LCM adapters on memq://
# (integration_closed_loop_memq_test).
foreach(scheme mvn)
  add_test(NAME control_lockstep_netns_${scheme}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_netns_test.sh $<TARGET_FILE:lvi_plant>
            $<TARGET_FILE:lvi_controller> ${LVI_SOURCE_DIR}/scenarios/paper.toml ${scheme})
  set_tests_properties(control_lockstep_netns_${scheme} PROPERTIES
    LABELS netns SKIP_RETURN_CODE 77 TIMEOUT 120 RESOURCE_LOCK lvi_realtime)
endforeach()

# The solver method per scenario; closed loop with the Bullet plant through lvi_sim's core.
lvi_add_gtest(control_solver_method_test SOURCES solver_method_test.cc LIBS lvi_sim_core)

# Issue 14: torque rows and the obstacle, closed loop with the Bullet plant in-process.
lvi_add_gtest(control_torque_rows_scenario_test SOURCES torque_rows_scenario_test.cc LIBS lvi_sim_core)

# Full-pose tasks (orientation error on SO(3), m = 6) and the Panda in closed loop.
lvi_add_gtest(control_pose_task_test SOURCES pose_task_test.cc LIBS lvi_control)

# Issue 22: the waypoint path and the circle in closed loop, every QP scheme (and on Bullet).
lvi_add_gtest(control_path_closed_loop_test SOURCES path_closed_loop_test.cc LIBS lvi_sim_core)
# Issue 22: streamed targets (planner, checks, closed loop, target lists).
lvi_add_gtest(control_target_test SOURCES target_test.cc LIBS lvi_sim_core)
