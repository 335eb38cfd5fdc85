# tools/: the command-line mains and scripts only; their libraries live in model/, metrics/, sim/.
foreach(tool lvi_model lvi_qp lvi_sim lvi_target logger fault keygen)
  add_subdirectory(${tool})
endforeach()
