lvi_add_gtest(arm_model_test SOURCES arm_model_test.cc LIBS lvi_model)
# The model's per-tick calls allocate nothing: heap calls counted at malloc
# (tests/common/malloc_counter.cc) in the library as it ships.
lvi_add_alloc_gtest(arm_model_nomalloc_test SOURCES arm_model_nomalloc_test.cc LIBS lvi_model)
lvi_add_gtest(urdf_test SOURCES urdf_test.cc LIBS lvi_model)
lvi_add_gtest(lvi_model_cli_test SOURCES lvi_model_cli_test.cc LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(lvi_model_cli_test PRIVATE LVI_MODEL_BIN="$<TARGET_FILE:lvi_model_cli>")
add_dependencies(lvi_model_cli_test lvi_model_cli)
# The Panda against oracles written in the test (URDF read with tinyxml2, independent kinematics).
lvi_add_gtest(panda_model_test SOURCES panda_test.cc LIBS lvi_model tinyxml2::tinyxml2)
# Prismatic joints (the UR5 on a rail, random mixed chains) against oracles written in the test.
lvi_add_gtest(prismatic_model_test SOURCES prismatic_test.cc LIBS lvi_model tinyxml2::tinyxml2)
# dH/dt in closed form and the schemes' exact Hdot / Jdot against finite differences (both arms).
lvi_add_gtest(mass_matrix_derivative_test SOURCES mass_matrix_derivative_test.cc LIBS lvi_model lvi_qp)
