# lvi_fault: fault injector and fault-log analyser (tools/fault/lvi_fault.cc). Added from
# tests/fault/CMakeLists.txt (and from tools/CMakeLists.txt if listed there); defined once.
if(TARGET lvi_fault)
  return()
endif()
if(NOT TARGET lvi_control OR NOT TARGET lvi_lcmtypes)
  message(STATUS "tools/fault: lvi_control or lvi_lcmtypes not defined; lvi_fault skipped")
  return()
endif()
add_executable(lvi_fault ${CMAKE_CURRENT_LIST_DIR}/lvi_fault.cc ${CMAKE_CURRENT_LIST_DIR}/hostile.cc)
target_include_directories(lvi_fault PRIVATE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fault PRIVATE lvi_control lvi_model lvi_lcmtypes lvi_channels lvi_wire_auth PkgConfig::LCM
  CLI11::CLI11 nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus lvi_warnings)
target_compile_definitions(lvi_fault PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
