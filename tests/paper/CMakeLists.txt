# The paper reproduction (issue 6): claims checked through lvi_sim_core, and the results
# script's verdict logic (tools/results) on synthetic runs.
lvi_add_gtest(paper_claims_test SOURCES paper_claims_test.cc LIBS lvi_sim_core)
lvi_add_gtest(paper_soft_task_test SOURCES soft_task_scenarios_test.cc LIBS lvi_sim_core)

# Debian's python3 with matplotlib and numpy (cmake/LviDependencies.cmake checks them).
add_test(NAME paper_results_script_test
         COMMAND ${LVI_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/results_script_test.py)
set_tests_properties(paper_results_script_test PROPERTIES TIMEOUT 300
                     ENVIRONMENT "LVI_SOURCE_DIR=${LVI_SOURCE_DIR}")
