# lvi_model: arm kinematics and dynamics from a URDF (pure: no LCM, no clock).
add_library(lvi_model arm_model.cc urdf_extras.cc)
target_include_directories(lvi_model PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_model
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 lvi_warnings)
