# cmake --install: the binaries, the data (URDFs, scenarios, plant config), the lcm-spy types jar
# and the scripts under a prefix, and the CMake package lvictl for other projects:
#
#   <prefix>/bin/                     lvi_controller lvi_plant lvi_logger lvi_sim lvi_model lvi_qp
#                                     lvi_keygen lvi_fault
#   <prefix>/share/lvictl/            models/ scenarios/ config/ (found by the binaries relative to
#                                     themselves: common/paths), java/lvi_lcmtypes.jar, tools/ (scripts)
#   <prefix>/lib/                     liblvi_model.a liblvi_qp.a liblvi_control.a (+ lvi_toml, lvi_paths)
#                                     liblvi_wire_auth.a liblvi_wire_view.a liblvi_robot_core.a
#                                     liblvi_robot_side.a
#   <prefix>/include/lvictl/          model/ qp/ controller/control/ common/{config,paths}/
#                                     lvi/ (message headers: lcm-gen's *.hpp, wire_*.h, channels.h)
#                                     plant/ (command_filter.h safe_stop.h plant_lcm.h robot_state.h)
#   <prefix>/lib/cmake/lvictl/        lvictlConfig.cmake, lvictlConfigVersion.cmake, lvictlTargets.cmake
#
# A consumer:  find_package(lvictl 0.1 REQUIRED)
#              target_link_libraries(app PRIVATE lvictl::lvi_control)   # or lvi_qp, lvi_model
#              target_link_libraries(bridge PRIVATE lvictl::lvi_robot_side) # a robot bridge
#              (lvictl::lvi_wire: the messages alone; docs/HARDWARE.md)
#              ${lvictl_DATA_DIR}/models/puma560/puma560.urdf
# tests/install/ installs into a temporary prefix and builds such a consumer and examples/
# against it.
include(CMakePackageConfigHelpers)

set(LVI_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/lvictl")
set(LVI_INSTALL_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}/lvictl")
set(LVI_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/lvictl")

# Binaries. They carry no path of this machine: they look for ../share/lvictl (common/paths).
install(TARGETS lvi_controller lvi_plant lvi_logger lvi_sim lvi_model_cli lvi_qp_tool lvi_keygen
                lvi_fault
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Data.
install(DIRECTORY ${LVI_SOURCE_DIR}/models ${LVI_SOURCE_DIR}/scenarios ${LVI_SOURCE_DIR}/config
        DESTINATION ${LVI_INSTALL_DATADIR})
if(LVI_BUILD_JAVA)
  install_jar(lvi_lcmtypes_java DESTINATION ${LVI_INSTALL_DATADIR}/java)
endif()
install(PROGRAMS ${LVI_SOURCE_DIR}/tools/launch.sh ${LVI_SOURCE_DIR}/tools/spy.sh
                 ${LVI_SOURCE_DIR}/tools/netns.sh ${LVI_SOURCE_DIR}/tools/scenario_settings.sh
        DESTINATION ${LVI_INSTALL_DATADIR}/tools)

# Libraries for other projects: the arm model, the QP schemes and solvers, the controller core
# (and the two small libraries the core links privately). Their include directory is the source
# tree here and include/lvictl once installed (headers keep their paths: "model/arm_model.h").
#
# And for a robot bridge (docs/HARDWARE.md): the messages (lcm-gen's headers, the MAC, the checked
# readers; lvi_wire links them all) and the plant's own robot-side pieces (the command filter and
# watchdog, the controlled stop, the LCM endpoint that checks commands and fills and signs
# states). A bridge links these instead of copying the rules, so that a change of the rules
# reaches every bridge with the next install.
add_library(lvi_wire INTERFACE)
target_link_libraries(lvi_wire INTERFACE lvi_wire_view lvi_wire_auth lvi_lcmtypes lvi_channels
                                         lvi_message_views)
foreach(_t lvi_channels lvi_message_views lvi_wire_auth lvi_wire_view)
  set_property(TARGET ${_t} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
               "$<BUILD_INTERFACE:${LVI_SOURCE_DIR}/lcmtypes/include>"
               "$<INSTALL_INTERFACE:${LVI_INSTALL_INCLUDEDIR}>")
endforeach()
get_target_property(_lcm_gen_dir lvi_lcmtypes INTERFACE_INCLUDE_DIRECTORIES)
set_property(TARGET lvi_lcmtypes PROPERTY INTERFACE_INCLUDE_DIRECTORIES
             "$<BUILD_INTERFACE:${_lcm_gen_dir}>" "$<INSTALL_INTERFACE:${LVI_INSTALL_INCLUDEDIR}>")
set_property(TARGET lvi_lcmtypes PROPERTY INTERFACE_SYSTEM_INCLUDE_DIRECTORIES
             "$<BUILD_INTERFACE:${_lcm_gen_dir}>" "$<INSTALL_INTERFACE:${LVI_INSTALL_INCLUDEDIR}>")
install(DIRECTORY ${LVI_SOURCE_DIR}/lcmtypes/include/lvi/ DESTINATION ${LVI_INSTALL_INCLUDEDIR}/lvi
        FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${_lcm_gen_dir}/lvi/ DESTINATION ${LVI_INSTALL_INCLUDEDIR}/lvi
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${LVI_SOURCE_DIR}/plant/command_filter.h ${LVI_SOURCE_DIR}/plant/safe_stop.h
              ${LVI_SOURCE_DIR}/plant/plant_lcm.h ${LVI_SOURCE_DIR}/plant/robot_state.h
        DESTINATION ${LVI_INSTALL_INCLUDEDIR}/plant)

set(_lvi_exported lvi_model lvi_qp lvi_control lvi_toml lvi_paths lvi_warnings
                  lvi_robot_core lvi_robot_side lvi_wire lvi_wire_view lvi_wire_auth lvi_lcmtypes
                  lvi_channels lvi_message_views lvi_transport lvi_clock)
foreach(_t IN LISTS _lvi_exported)
  get_target_property(_type ${_t} TYPE)
  if(NOT _type STREQUAL "INTERFACE_LIBRARY" AND NOT _t MATCHES "^lvi_wire_")
    set_property(TARGET ${_t} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
                 "$<BUILD_INTERFACE:${LVI_SOURCE_DIR}>" "$<INSTALL_INTERFACE:${LVI_INSTALL_INCLUDEDIR}>")
  endif()
endforeach()
# lvi_clock is header-only (an INTERFACE library: the loop above leaves those alone).
set_property(TARGET lvi_clock PROPERTY INTERFACE_INCLUDE_DIRECTORIES
             "$<BUILD_INTERFACE:${LVI_SOURCE_DIR}>" "$<INSTALL_INTERFACE:${LVI_INSTALL_INCLUDEDIR}>")
# lvi_warnings only reaches consumers as $<LINK_ONLY:...> of the static libraries: no flags.
install(TARGETS ${_lvi_exported} EXPORT lvictlTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(_d model qp controller/control common/config common/paths common/transport common/clock)
  install(DIRECTORY ${LVI_SOURCE_DIR}/${_d}/ DESTINATION ${LVI_INSTALL_INCLUDEDIR}/${_d}
          FILES_MATCHING PATTERN "*.h")
endforeach()

install(EXPORT lvictlTargets NAMESPACE lvictl:: DESTINATION ${LVI_INSTALL_CMAKEDIR})
configure_package_config_file(${LVI_SOURCE_DIR}/cmake/lvictlConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cmake/lvictlConfig.cmake
  INSTALL_DESTINATION ${LVI_INSTALL_CMAKEDIR}
  PATH_VARS LVI_INSTALL_DATADIR LVI_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/lvictlConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/lvictlConfig.cmake
              ${CMAKE_BINARY_DIR}/cmake/lvictlConfigVersion.cmake
        DESTINATION ${LVI_INSTALL_CMAKEDIR})
