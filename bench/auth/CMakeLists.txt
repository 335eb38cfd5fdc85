# Cost of message authentication per message: lvi::wire (libsodium keyed BLAKE2b) against
# libsodium's HMACs and OpenSSL 3's EVP_MAC (docs/SECURITY.md, "Cost"). Run:
#   build/bench/auth/auth_bench
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_executable(auth_bench auth_bench.cc)
target_link_libraries(auth_bench PRIVATE lvi_wire_auth lvi_lcmtypes lvi_channels OpenSSL::Crypto PkgConfig::SODIUM lvi_warnings)
