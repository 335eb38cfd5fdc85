# lvi_model: evaluate the arm model at one state and print it as JSON.
# (The target is lvi_model_cli because the library in model/ is lvi_model.)
add_executable(lvi_model_cli lvi_model_main.cc)
set_target_properties(lvi_model_cli PROPERTIES OUTPUT_NAME lvi_model)
target_link_libraries(lvi_model_cli PRIVATE lvi_model CLI11::CLI11 nlohmann_json::nlohmann_json
                                            lvi_warnings)
target_link_libraries(lvi_model_cli PRIVATE lvi_paths)
target_link_libraries(lvi_model_cli PRIVATE lvi_cli_opt)   # its own sources at -O1 (cmake/LviWarnings.cmake)
