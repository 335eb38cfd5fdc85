# A project outside lvictl's tree: finds the installed package and links the model, the QP
# schemes and solver, and the controller core (tests/install/install_test.sh builds and runs it).
cmake_minimum_required(VERSION 3.22)
project(lvictl_consumer LANGUAGES CXX)
find_package(lvictl 0.1 REQUIRED)
add_executable(consumer main.cc)
target_compile_features(consumer PRIVATE cxx_std_17)
target_link_libraries(consumer PRIVATE lvictl::lvi_control lvictl::lvi_qp lvictl::lvi_model)
