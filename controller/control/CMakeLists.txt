# lvi_control: task, scenario files, safety filters and the pure controller Step
# (no LCM, no clock).
add_library(lvi_control task.cc path.cc target.cc scenario.cc safety.cc controller.cc resume.cc obstacle.cc)
target_include_directories(lvi_control PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_control
  PUBLIC lvi_model lvi_qp Eigen3::Eigen
  PRIVATE lvi_toml lvi_paths lvi_warnings)
