# The controller node and its loop (controller/lcm/controller_node.h, controller/main/control_loop.h):
# the real loop against the real plant loop over memq:// (no root), and the allocation proofs.
lvi_add_gtest(node_control_loop_test SOURCES control_loop_test.cc LIBS lvi_control_loop lvi_sim_core)
target_include_directories(node_control_loop_test PRIVATE ${LVI_SOURCE_DIR})
target_compile_definitions(node_control_loop_test PRIVATE LVI_CONTROLLER_BIN="$<TARGET_FILE:lvi_controller>")
add_dependencies(node_control_loop_test lvi_controller)
lvi_add_gtest(node_controller_node_test SOURCES controller_node_test.cc LIBS lvi_controller_lcm lvi_sim_core)
# The allocation proofs: the loop and the node as they ship, heap calls counted at malloc.
lvi_add_alloc_gtest(node_loop_alloc_test SOURCES loop_alloc_test.cc LIBS lvi_control_loop)
lvi_add_gtest(node_target_node_test SOURCES target_node_test.cc LIBS lvi_controller_lcm)
lvi_add_alloc_gtest(node_target_alloc_test SOURCES target_alloc_test.cc LIBS lvi_controller_lcm)
# lvi_controller --warm: a SchemeQp between two Steps changes no command (bit for bit).
lvi_add_gtest(node_warm_test SOURCES warm_test.cc LIBS lvi_control)
target_include_directories(node_warm_test PRIVATE ${LVI_SOURCE_DIR})
# lvi_controller --warm's wire half (controller/main/tick_warmer.h): the node's bytes, the node's state.
lvi_add_gtest(node_tick_warmer_test SOURCES tick_warmer_test.cc LIBS lvi_control_loop)
