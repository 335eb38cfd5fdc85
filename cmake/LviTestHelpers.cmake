# Test-build helpers (included from tests/CMakeLists.txt).
#
# lvi_add_alloc_gtest(<name> SOURCES ... LIBS ...)
#   An allocation test: lvi_add_gtest plus the malloc-level counter (tests/common/malloc_counter.cc)
#   linked into the executable. LIBS are the libraries as they ship (Release flags): the counter
#   sees every heap call of the code that runs in the robot, Eigen's included (it allocates
#   through malloc, not operator new).
function(lvi_add_alloc_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  lvi_add_gtest(${name} SOURCES ${ARG_SOURCES} ${LVI_SOURCE_DIR}/tests/common/malloc_counter.cc
                LIBS ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${LVI_SOURCE_DIR})
endfunction()
