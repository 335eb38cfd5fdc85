lvi_add_gtest(arm_model_test SOURCES arm_model_test.cc LIBS lvi_model)
# The model sources are compiled into this test again with EIGEN_RUNTIME_NO_MALLOC and
# assertions on (-UNDEBUG), so Eigen's allocation guard is live inside the library code too.
lvi_add_gtest(arm_model_nomalloc_test
  SOURCES arm_model_nomalloc_test.cc
          ${LVI_SOURCE_DIR}/controller/model/arm_model.cc
          ${LVI_SOURCE_DIR}/controller/model/urdf_extras.cc
  LIBS Eigen3::Eigen urdfdom::urdfdom_model tinyxml2::tinyxml2)
target_include_directories(arm_model_nomalloc_test PRIVATE ${LVI_SOURCE_DIR})
target_compile_definitions(arm_model_nomalloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(arm_model_nomalloc_test PRIVATE -UNDEBUG)
lvi_add_gtest(urdf_test SOURCES urdf_test.cc LIBS lvi_model)
if(TARGET lvi_model_cli)
  lvi_add_gtest(lvi_model_cli_test SOURCES lvi_model_cli_test.cc LIBS nlohmann_json::nlohmann_json)
  target_compile_definitions(lvi_model_cli_test PRIVATE LVI_MODEL_BIN="$<TARGET_FILE:lvi_model_cli>")
  add_dependencies(lvi_model_cli_test lvi_model_cli)
endif()
