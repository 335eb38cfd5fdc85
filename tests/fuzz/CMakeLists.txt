# Fuzz targets (libFuzzer) for every decode-and-validate path: the plant's command path, the
# controller's state path, the logger's channels, the scenario and plant-config parsers, the
# URDF loader. Two ways to build them:
#   - the normal (GCC) build: fuzz_<t>_replay runs each target once on its committed corpus
#     (corpus/<t>/) as a regression test, and the test fuzz_libfuzzer runs run_fuzz.sh, which
#     builds the real libFuzzer binaries in a separate clang build directory and fuzzes each
#     target for a fixed time (LABEL fuzz);
#   - a clang build configured with -DLVI_FUZZ=ON (what run_fuzz.sh does): fuzz_<t> binaries.
option(LVI_FUZZ "build the libFuzzer targets (clang only)" OFF)

set(_fuzz_targets plant_command controller_state logger scenario plant_config urdf)
set(_libs_plant_command lvi_plant_lcm lvi_plant_core lvi_model lvi_lcmtypes PkgConfig::LCM)
set(_libs_controller_state lvi_control_loop lvi_controller_lcm lvi_control lvi_lcmtypes)
set(_libs_logger lvi_logger_core lvi_metrics lvi_model lvi_lcmtypes lvi_channels PkgConfig::LCM)
set(_libs_scenario lvi_control lvi_model)
set(_libs_plant_config lvi_plant_config lvi_plant_core lvi_model)
set(_libs_urdf lvi_plant_core lvi_model)

function(_lvi_fuzz_common target t)
  target_include_directories(${target} PRIVATE ${LVI_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${_libs_${t}})
  target_compile_definitions(${target} PRIVATE
    LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}" LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
endfunction()

if(LVI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LVI_FUZZ=ON needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  foreach(_t ${_fuzz_targets})
    add_executable(fuzz_${_t} fuzz_${_t}.cc)
    _lvi_fuzz_common(fuzz_${_t} ${_t})
    target_compile_options(fuzz_${_t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${_t} PRIVATE -fsanitize=fuzzer)
  endforeach()
  return()
endif()

foreach(_t ${_fuzz_targets})
  add_executable(fuzz_${_t}_replay fuzz_${_t}.cc replay_main.cc)
  _lvi_fuzz_common(fuzz_${_t}_replay ${_t})
  target_link_libraries(fuzz_${_t}_replay PRIVATE lvi_warnings)
  add_test(NAME fuzz_replay_${_t}
           COMMAND fuzz_${_t}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_t})
  set_tests_properties(fuzz_replay_${_t} PROPERTIES TIMEOUT 300 ENVIRONMENT "LCM_DEFAULT_URL=memq://")
endforeach()

# The findings (reproducers of fixed crashes, tests/fuzz/findings/<target>_<what>) replayed through
# the same entry point in every build: fuzz_findings_<target>. A file that names no target is a
# configuration error, so a finding cannot be committed and then never run.
file(GLOB _findings RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/findings ${CMAKE_CURRENT_SOURCE_DIR}/findings/*)
set(_claimed)
foreach(_t ${_fuzz_targets})
  set(_mine)
  foreach(_f ${_findings})
    if(_f MATCHES "^${_t}_")
      list(APPEND _mine ${CMAKE_CURRENT_SOURCE_DIR}/findings/${_f})
      list(APPEND _claimed ${_f})
    endif()
  endforeach()
  if(_mine)
    add_test(NAME fuzz_findings_${_t} COMMAND fuzz_${_t}_replay ${_mine})
    set_tests_properties(fuzz_findings_${_t} PROPERTIES TIMEOUT 120 ENVIRONMENT "LCM_DEFAULT_URL=memq://")
  endif()
endforeach()
foreach(_f ${_findings})
  if(NOT _f IN_LIST _claimed)
    message(FATAL_ERROR "tests/fuzz/findings/${_f}: the name must start with a target name and '_' "
                        "(${_fuzz_targets})")
  endif()
endforeach()

# Seed inputs for the message targets (run once; output committed under corpus/).
add_executable(lvi_fuzz_make_corpus make_corpus.cc)
target_include_directories(lvi_fuzz_make_corpus PRIVATE ${LVI_SOURCE_DIR})
target_link_libraries(lvi_fuzz_make_corpus PRIVATE lvi_lcmtypes lvi_warnings)

# libFuzzer in CI: a separate clang build, LVI_FUZZ_SECONDS per target (default 10 s: 6 targets,
# 1 minute of fuzzing; tools/test.sh --full: 300 s each). Configuration fails without clang and
# libFuzzer (cmake/LviDependencies.cmake); run_fuzz.sh's exit 77 is a failure in tools/test.sh.
# LVI_FUZZ_OPT: the clang build's -O level, 0 by default (it compiles in about half the time of -O1;
# tools/test.sh --full uses 1 for its long runs).
set(LVI_FUZZ_SECONDS 10 CACHE STRING "seconds of libFuzzer per target in the fuzz_libfuzzer test")
set(LVI_FUZZ_OPT 0 CACHE STRING "optimisation level (0-3) of the fuzz_libfuzzer clang build")
add_test(NAME fuzz_libfuzzer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh --seconds ${LVI_FUZZ_SECONDS} --opt ${LVI_FUZZ_OPT}
                 --build ${CMAKE_BINARY_DIR}/fuzz-clang)
# COST: the longest test (a clang build and 6 fuzzing runs, ~150 s) starts first, so the rest of the
# suite runs beside it; a fresh clone has no ctest cost data, and ctest started it last, alone (it
# was RUN_SERIAL), which made it the suite's 150 s tail. libFuzzer runs for fixed seconds, so a
# shared CPU means fewer executions, not a failure. PROCESSORS 2: its clang build runs two
# compile jobs (LVI_JOBS), so ctest -j counts it as two tests (tools/test.sh runs one test more
# than there are cores).
set_tests_properties(fuzz_libfuzzer PROPERTIES LABELS fuzz TIMEOUT 2400 SKIP_RETURN_CODE 77
                     COST 10000 PROCESSORS 2)
