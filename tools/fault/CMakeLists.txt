# lvi_fault: fault injector and fault-log analyser (tools/fault/lvi_fault.cc). Added from
# tests/fault/CMakeLists.txt (and from tools/CMakeLists.txt if listed there); defined once.
if(TARGET lvi_fault)
  return()
endif()
if(NOT TARGET lvi_control OR NOT TARGET lvi_lcmtypes)
  message(STATUS "tools/fault: lvi_control or lvi_lcmtypes not defined; lvi_fault skipped")
  return()
endif()
# The hostile-traffic generator: lvi_fault hostile, and in-process tests (tests/integration).
add_library(lvi_fault_hostile STATIC ${CMAKE_CURRENT_LIST_DIR}/hostile.cc)
target_include_directories(lvi_fault_hostile PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fault_hostile PUBLIC lvi_lcmtypes lvi_channels PkgConfig::LCM
  PRIVATE nlohmann_json::nlohmann_json lvi_warnings)

add_executable(lvi_fault ${CMAKE_CURRENT_LIST_DIR}/lvi_fault.cc)
target_include_directories(lvi_fault PRIVATE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fault PRIVATE lvi_fault_hostile lvi_control lvi_model lvi_lcmtypes lvi_channels lvi_wire_auth PkgConfig::LCM
  CLI11::CLI11 nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus lvi_warnings)
target_compile_definitions(lvi_fault PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
