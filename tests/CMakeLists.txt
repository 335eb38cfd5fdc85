# GoogleTest suite; every test is registered with gtest_discover_tests so ctest lists it.
# lvi_add_gtest(<name> SOURCES ... LIBS ...)
function(lvi_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main lvi_warnings)
  target_compile_definitions(${name} PRIVATE
    LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}" LVI_SOURCE_DIR="${LVI_SOURCE_DIR}")
  # The test's own sources at -O1 in Release (after -O3 on the command line, so it wins): they
  # compile in about three quarters of the time (tools/test.sh time, docs/TESTING.md); the code
  # under test is the libraries, which keep the build type's flags.
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

include(${LVI_SOURCE_DIR}/cmake/LviTestHelpers.cmake)

# The checker tools/test.sh trusts to say what ran (tests/check_junit.py) fails when it should.
add_test(NAME check_junit_test COMMAND ${LVI_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_junit_test.py)
set_tests_properties(check_junit_test PROPERTIES TIMEOUT 60)

foreach(area common lcm model qp plant control node integration tools paper fault fuzz install view)
  add_subdirectory(${area})
endforeach()
