cmake_minimum_required(VERSION 3.22)
project(lvictl VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the controller's timing targets are for optimised code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(LVI_WERROR "Treat warnings as errors (on in CI builds)" OFF)
option(LVI_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LVI_BUILD_BENCH "Build the benchmarks" ON)
option(LVI_BUILD_JAVA "Build the LCM types jar for lcm-spy" ON)
option(LVI_BUILD_PYTHON "Build the Python package lvictl (python/, docs/PYTHON.md)" ON)
option(LVI_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(cmake/LviWarnings.cmake)
include(cmake/LviDependencies.cmake)
include(cmake/LcmGen.cmake)

include(GNUInstallDirs)

# The source tree, for include paths and for tests and benchmarks (which read the tree's files).
# No binary has a path of this machine compiled in: they find models/, scenarios/ and config/
# through common/paths (share/lvictl beside an ancestor of the executable). In the build tree
# that is <build>/share/lvictl, a link to the source tree made here; installed, it is
# <prefix>/share/lvictl (cmake/LviInstall.cmake).
set(LVI_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(LVI_DEFAULT_URDF "${LVI_SOURCE_DIR}/models/puma560/puma560.urdf")  # tests and benchmarks only
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/share")
if(IS_SYMLINK "${CMAKE_BINARY_DIR}/share/lvictl" OR NOT EXISTS "${CMAKE_BINARY_DIR}/share/lvictl")
  file(CREATE_LINK "${LVI_SOURCE_DIR}" "${CMAKE_BINARY_DIR}/share/lvictl" SYMBOLIC)  # (re)points it here
endif()

if(LVI_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

# The tree is the architecture (see docs/DESIGN.md):
add_subdirectory(lcmtypes)              # message definitions -> C++ headers, Java jar
add_subdirectory(common)                # header-only pieces shared by controller and tools (lvi_stats)
add_subdirectory(model)                 # arm model: kinematics and dynamics from URDF (pure; plant and controller)
add_subdirectory(qp)                    # the five QP schemes, conventional schemes, LVI solver (pure)
add_subdirectory(controller/control)    # task, scenario, controller Step (pure)
add_subdirectory(controller/lcm)        # controller <-> LCM adapter
add_subdirectory(controller/main)       # lvi_controller: clock and transport
add_subdirectory(plant)                 # Bullet plant core, LCM adapter, lvi_plant
add_subdirectory(metrics)               # run metrics (pure) and the logger's LCM core
add_subdirectory(sim)                   # in-process closed loop and the hostile-traffic generator
add_subdirectory(tools)                 # lvi_model, lvi_qp, lvi_sim, lvi_logger, scripts
if(LVI_BUILD_PYTHON)
  add_subdirectory(python)              # import lvictl: bindings of the above (docs/PYTHON.md)
endif()
include(cmake/LviInstall.cmake)        # cmake --install and find_package(lvictl)
if(LVI_BUILD_TESTS OR LVI_BUILD_BENCH)
  include(cmake/LviQpTestSupport.cmake) # QP generators and judge shared by tests/qp and bench/qp
endif()
if(LVI_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LVI_BUILD_BENCH)
  add_subdirectory(bench)
endif()
