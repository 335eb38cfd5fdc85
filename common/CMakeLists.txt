# common/: small header-only pieces shared by the controller and the tools, with no dependency on
# either (the controller must not depend on tools/).

# lvi_stats: fixed-memory streaming statistics (common/stats/histogram.h).
add_library(lvi_stats INTERFACE)
target_include_directories(lvi_stats INTERFACE ${LVI_SOURCE_DIR})
target_compile_features(lvi_stats INTERFACE cxx_std_17)

# Its tests live in tests/common/. tests/CMakeLists.txt adds only the areas it lists; unless it
# lists "common", they are included from here once tests/ has been processed (lvi_add_gtest is
# defined then). A deferred call may not add a subdirectory, so the file is include()d.
function(lvi_common_add_tests)
  if(LVI_BUILD_TESTS AND COMMAND lvi_add_gtest AND NOT TARGET histogram_test
     AND EXISTS ${LVI_SOURCE_DIR}/tests/common/CMakeLists.txt)
    include(${LVI_SOURCE_DIR}/tests/common/CMakeLists.txt)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL lvi_common_add_tests)
