# lvi_logger: the binary (clock, signals, flags); the library is metrics/ (lvi_logger_core).
add_executable(lvi_logger logger_main.cc)
target_link_libraries(lvi_logger PRIVATE lvi_logger_core lvi_model CLI11::CLI11 lvi_warnings)
target_link_libraries(lvi_logger PRIVATE lvi_paths lvi_transport)
