# common/: small header-only pieces shared by the controller and the tools, with no dependency on
# either (the controller must not depend on tools/).

# lvi_stats: fixed-memory streaming statistics (common/stats/histogram.h).
add_library(lvi_stats INTERFACE)
target_include_directories(lvi_stats INTERFACE ${LVI_SOURCE_DIR})
target_compile_features(lvi_stats INTERFACE cxx_std_17)

# Its tests live in tests/common/. tests/CMakeLists.txt adds only the areas it lists, so unless it
# lists "common" they are added from here once tests/ has been processed (lvi_add_gtest defined).
function(lvi_common_add_tests)
  if(LVI_BUILD_TESTS AND COMMAND lvi_add_gtest AND NOT TARGET histogram_test
     AND EXISTS ${LVI_SOURCE_DIR}/tests/common/CMakeLists.txt)
    add_subdirectory(${LVI_SOURCE_DIR}/tests/common ${CMAKE_BINARY_DIR}/tests/common)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL lvi_common_add_tests)
