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
endif()
if(LVI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
