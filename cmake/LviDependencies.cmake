# Every dependency comes from Debian 12 packages (tools/install-deps.sh); nothing is
# vendored and nothing is downloaded at configure time.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)           # Eigen3::Eigen

# Bullet in double precision: Debian ships it as the *-float64 libraries. The pkg-config
# file carries -DBT_USE_DOUBLE_PRECISION, which must match the library's build.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
add_library(lvi::bullet INTERFACE IMPORTED)
target_link_libraries(lvi::bullet INTERFACE PkgConfig::BULLET)
get_target_property(_bullet_inc PkgConfig::BULLET INTERFACE_INCLUDE_DIRECTORIES)
set_target_properties(lvi::bullet PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${_bullet_inc}")

# LCM 1.3.1 has no CMake package config: pkg-config and our own lcm-gen rule (LcmGen.cmake).
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)

# Message authentication (lvi/wire_auth.h): libsodium's keyed BLAKE2b. OpenSSL's libcrypto is
# only measured against it in bench/auth (docs/SECURITY.md, "Cost").
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

find_package(urdfdom REQUIRED)                          # urdfdom_model
find_package(tinyxml2 REQUIRED)                         # tinyxml2::tinyxml2 (transmissions)
find_package(CLI11 CONFIG QUIET)                        # CLI parsing (header-only)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 SYSTEM INTERFACE ${CLI11_INCLUDE_DIR})
endif()
find_package(nlohmann_json 3.10 REQUIRED)               # nlohmann_json::nlohmann_json
find_package(tomlplusplus REQUIRED)                     # tomlplusplus::tomlplusplus (scenario/config files)

if(LVI_BUILD_TESTS)
  find_package(GTest REQUIRED)
  # What the test suite needs beyond the libraries; the README promises every one of these tests,
  # so a missing tool stops the configuration instead of silently dropping or skipping tests.
  # tools/install-deps.sh installs them all.
  #   python3 + matplotlib + numpy: paper_results_script_test, lockstep/fault checks, figures
  find_program(LVI_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT LVI_PYTHON3)
    message(FATAL_ERROR "tests: python3 not found (Debian's /usr/bin/python3; tools/install-deps.sh)")
  endif()
  execute_process(COMMAND ${LVI_PYTHON3} -c "import matplotlib, numpy, tomllib"
                  RESULT_VARIABLE _py_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _py_rc EQUAL 0)
    message(FATAL_ERROR "tests: ${LVI_PYTHON3} cannot import matplotlib, numpy and tomllib "
                        "(python3-matplotlib python3-numpy; tools/install-deps.sh)")
  endif()
  #   java + xvfb-run: spy_netns_test (lcm-spy with the types jar, headless)
  find_program(LVI_JAVA java)
  find_program(LVI_XVFB_RUN xvfb-run)
  if(NOT LVI_JAVA OR NOT LVI_XVFB_RUN)
    message(FATAL_ERROR "tests: spy_netns_test needs java and xvfb-run (default-jdk-headless xvfb xauth; "
                        "tools/install-deps.sh)")
  endif()
  #   clang + libFuzzer: fuzz_libfuzzer (tests/fuzz/run_fuzz.sh builds the targets with clang)
  find_program(LVI_CLANGXX NAMES clang++ clang++-14)
  if(NOT LVI_CLANGXX)
    message(FATAL_ERROR "tests: fuzz_libfuzzer needs clang++ (clang; tools/install-deps.sh)")
  endif()
  set(_fz "${CMAKE_BINARY_DIR}/CMakeFiles/lvi_libfuzzer_check.cc")
  file(WRITE "${_fz}" "extern \"C\" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }\n")
  execute_process(COMMAND ${LVI_CLANGXX} -fsanitize=fuzzer "${_fz}" -o "${_fz}.bin"
                  RESULT_VARIABLE _fz_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _fz_rc EQUAL 0)
    message(FATAL_ERROR "tests: ${LVI_CLANGXX} cannot link -fsanitize=fuzzer (libclang-rt-14-dev; "
                        "tools/install-deps.sh)")
  endif()
endif()
if(LVI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
