# Message definitions (package lvi). Listed explicitly; see cmake/LcmGen.cmake.
set(LVI_LCM_FILES
  joint_state_t.lcm
  joint_command_t.lcm
  control_status_t.lcm
  task_target_t.lcm)

lvi_lcm_cpp(lvi_lcmtypes PACKAGE lvi FILES ${LVI_LCM_FILES})
if(LVI_BUILD_JAVA)
  lvi_lcm_java(lvi_lcmtypes_java PACKAGE lvi FILES ${LVI_LCM_FILES} JAR lvi_lcmtypes)
endif()
if(LVI_BUILD_PYTHON)  # the package lvi next to lvictl (python/CMakeLists.txt)
  lvi_lcm_python(lvi_lcmtypes_python PACKAGE lvi FILES ${LVI_LCM_FILES} OUT_DIR "${CMAKE_BINARY_DIR}/python")
endif()

# Channel names in one place for C++ code.
add_library(lvi_channels INTERFACE)
target_include_directories(lvi_channels INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Message authentication (MAC over every encoded message), next to the layout checks.
add_library(lvi_wire_auth STATIC wire_auth.cc)
target_include_directories(lvi_wire_auth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lvi_wire_auth PUBLIC PkgConfig::SODIUM PRIVATE lvi_warnings)

# The one checked conversion of each received message into a view (MAC, layout, decode, fields).
add_library(lvi_wire_view STATIC wire_view.cc)
target_include_directories(lvi_wire_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lvi_wire_view PUBLIC lvi_lcmtypes lvi_wire_auth PRIVATE lvi_warnings)
# The view structs alone (no LCM header): what the pure cores take.
add_library(lvi_message_views INTERFACE)
target_include_directories(lvi_message_views INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
