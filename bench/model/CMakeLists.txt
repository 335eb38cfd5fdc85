add_executable(bench_model bench_model.cc)
target_link_libraries(bench_model PRIVATE lvi_model benchmark::benchmark lvi_warnings)
target_compile_definitions(bench_model PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}"
                                               LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
# Pinocchio, the peer for the Panda terms: built in only when found (never required, never
# fetched by the build). bench/model/setup_pinocchio.sh says how to get it (PyPI `pin` into a venv
# outside the repository) and configures with -DLVI_PINOCCHIO_PREFIX=<venv>/.../cmeel.prefix,
# which is searched in this directory's scope only (that prefix also holds urdfdom, tinyxml2 and
# console_bridge, which the rest of the build must keep taking from the system).
# Only pinocchio_default is linked (no Pinocchio URDF parser: it would bring a second urdfdom).
set(LVI_PINOCCHIO_PREFIX "" CACHE PATH "prefix holding lib/cmake/pinocchio (bench_model's peer; optional)")
if(LVI_PINOCCHIO_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${LVI_PINOCCHIO_PREFIX}")
endif()
find_package(pinocchio QUIET)
if(pinocchio_FOUND)
  message(STATUS "bench_model: Pinocchio ${pinocchio_VERSION} found: the Panda comparison is built")
  target_link_libraries(bench_model PRIVATE pinocchio::pinocchio_default)
  target_compile_definitions(bench_model PRIVATE LVI_HAVE_PINOCCHIO=1)
else()
  message(STATUS "bench_model: Pinocchio not found: the Panda comparison is left out (bench/model/setup_pinocchio.sh)")
endif()
