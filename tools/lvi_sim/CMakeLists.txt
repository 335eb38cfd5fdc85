# lvi_sim: the in-process closed loop's binary; the library is sim/ (lvi_sim_core).
add_executable(lvi_sim lvi_sim.cc)
target_link_libraries(lvi_sim PRIVATE lvi_sim_core CLI11::CLI11 lvi_warnings)
target_link_libraries(lvi_sim PRIVATE lvi_paths)
