# The paper reproduction (issue 6): claims checked through lvi_sim_core, and the results
# script's verdict logic (tools/results) on synthetic runs.
lvi_add_gtest(paper_claims_test SOURCES paper_claims_test.cc LIBS lvi_sim_core)
lvi_add_gtest(paper_soft_task_test SOURCES soft_task_scenarios_test.cc LIBS lvi_sim_core)

# The scripts use the lvictl package: the venv's python (Debian's with matplotlib and numpy) and
# this build's package (python/CMakeLists.txt).
if(LVI_BUILD_PYTHON)
  add_test(NAME paper_results_script_test
           COMMAND ${LVI_PY_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/results_script_test.py)
  set_tests_properties(paper_results_script_test PROPERTIES TIMEOUT 300
                       ENVIRONMENT "LVI_SOURCE_DIR=${LVI_SOURCE_DIR};PYTHONPATH=${LVI_PY_DIR}")
endif()
