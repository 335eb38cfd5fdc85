# lvi_keygen: a new message-authentication key file (lvi/wire_auth.h).
add_executable(lvi_keygen lvi_keygen_main.cc)
target_link_libraries(lvi_keygen PRIVATE lvi_wire_auth lvi_cli CLI11::CLI11 lvi_warnings)
target_link_libraries(lvi_keygen PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
