# The viewer's tests (docs/VIEWER.md, "Tests"): one ctest per pytest file, with the lvictl package of
# this build. Labels: python (geometry, CLI), browser (a headless Chromium), netns (a namespace; root).
if(NOT LVI_BUILD_PYTHON)
  return()
endif()
function(lvi_view_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LABELS" ${ARGN})
  add_test(NAME view_${name}
    COMMAND "${LVI_PY_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py")
  set_tests_properties(view_${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${LVI_PY_DIR};LVI_BUILD_DIR=${CMAKE_BINARY_DIR};LVI_SOURCE_DIR=${LVI_SOURCE_DIR}"
    LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
endfunction()
lvi_view_test(geometry LABELS python TIMEOUT 300)
lvi_view_test(cli LABELS python TIMEOUT 300)
lvi_view_test(browser_saved LABELS browser TIMEOUT 300)
# The live tests share one namespace (tools/netns.sh run): the bus, the viewer, the browser.
add_test(NAME view_browser_live_netns
  COMMAND "${LVI_SOURCE_DIR}/tools/netns.sh" run -- "${LVI_PY_EXECUTABLE}" -m pytest -q -p no:cacheprovider
          "${CMAKE_CURRENT_SOURCE_DIR}/test_browser_live.py")
set_tests_properties(view_browser_live_netns PROPERTIES
  ENVIRONMENT "PYTHONPATH=${LVI_PY_DIR};LVI_BUILD_DIR=${CMAKE_BINARY_DIR};LVI_SOURCE_DIR=${LVI_SOURCE_DIR}"
  LABELS "browser;netns" TIMEOUT 300)
