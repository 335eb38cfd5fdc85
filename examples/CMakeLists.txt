# lvictl's examples, built out of tree against an installed prefix (docs/HARDWARE.md):
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-examples
# Nothing here includes the lvictl source tree: only the installed package and these files.
#   embed_step  Controller::Step inside a libfranka-style 1 kHz torque callback (no bus)
#   bridge      a robot-side bridge for lvi_controller over LCM, reusing the plant's own rules
# tests/install/install_test.sh builds and runs both.
cmake_minimum_required(VERSION 3.22)
project(lvictl_examples LANGUAGES CXX)
find_package(lvictl 0.1 REQUIRED)

add_executable(embed_step embed_step.cc alloc_count.cc)
target_compile_features(embed_step PRIVATE cxx_std_17)
target_link_libraries(embed_step PRIVATE lvictl::lvi_control lvictl::lvi_model)

add_executable(bridge bridge/bridge.cc)
target_compile_features(bridge PRIVATE cxx_std_17)
target_include_directories(bridge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bridge PRIVATE lvictl::lvi_robot_side lvictl::lvi_wire lvictl::lvi_model)
