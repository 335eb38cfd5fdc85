# lvi_qp: solve one QP (or a warm-started sequence) given as JSON. The library target is also
# called lvi_qp, so the executable target is lvi_qp_tool with output name lvi_qp.
add_executable(lvi_qp_tool lvi_qp_main.cc)
set_target_properties(lvi_qp_tool PROPERTIES OUTPUT_NAME lvi_qp)
target_link_libraries(lvi_qp_tool PRIVATE lvi_qp CLI11::CLI11 nlohmann_json::nlohmann_json
                      lvi_warnings)
target_link_libraries(lvi_qp_tool PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
