# lvi_control: task, scenario files, safety filters and the pure controller Step
# (no LCM, no clock).
set(LVI_QP_TARGET lvi_qp CACHE STRING "Target name of the QP schemes and solver library")
if(NOT TARGET ${LVI_QP_TARGET})
  message(STATUS "controller/control: target ${LVI_QP_TARGET} not defined yet; lvi_control skipped")
  return()
endif()
add_library(lvi_control task.cc scenario.cc safety.cc controller.cc resume.cc)
target_include_directories(lvi_control PUBLIC ${LVI_SOURCE_DIR})
target_compile_definitions(lvi_control PRIVATE
  LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}" LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
target_link_libraries(lvi_control
  PUBLIC lvi_model ${LVI_QP_TARGET} Eigen3::Eigen
  PRIVATE tomlplusplus::tomlplusplus lvi_warnings)
