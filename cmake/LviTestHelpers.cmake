# Test-build helpers (included from tests/CMakeLists.txt).
#
# lvi_nomalloc_copy(<target>)
#   Defines <target>_nomalloc: a static library built from <target>'s own source list (read from
#   the target, so it never drifts), with its include directories, definitions, options and
#   link libraries (its own sources at -O1), plus EIGEN_RUNTIME_NO_MALLOC and -UNDEBUG as PUBLIC
#   flags: Eigen's runtime allocation guard (an eigen_assert) is compiled into the library code
#   under test and into every test that links the copy. Links to another library that already has a _nomalloc copy
#   are redirected to it, so a test binary holds one definition of every Eigen inline (call
#   lvi_nomalloc_copy on dependencies first). Built only for the allocation tests (EXCLUDE_FROM_ALL
#   unless a test links it).
function(_lvi_nomalloc_map out)
  set(mapped)
  foreach(l IN LISTS ARGN)
    if(l MATCHES "^\\$<LINK_ONLY:(.+)>$")
      set(inner "${CMAKE_MATCH_1}")
      if(TARGET "${inner}_nomalloc")
        set(l "$<LINK_ONLY:${inner}_nomalloc>")
      endif()
    elseif(TARGET "${l}_nomalloc")
      set(l "${l}_nomalloc")
    endif()
    list(APPEND mapped "${l}")
  endforeach()
  set(${out} "${mapped}" PARENT_SCOPE)
endfunction()

function(lvi_nomalloc_copy target)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "lvi_nomalloc_copy: ${target} is not defined")
  endif()
  set(copy ${target}_nomalloc)
  if(TARGET ${copy})
    return()
  endif()
  get_target_property(srcs ${target} SOURCES)
  get_target_property(dir ${target} SOURCE_DIR)
  set(abs)
  foreach(s IN LISTS srcs)
    if(IS_ABSOLUTE "${s}" OR s MATCHES "^\\$<")
      list(APPEND abs "${s}")
    else()
      list(APPEND abs "${dir}/${s}")
    endif()
  endforeach()
  add_library(${copy} STATIC EXCLUDE_FROM_ALL ${abs})
  foreach(prop INCLUDE_DIRECTORIES COMPILE_DEFINITIONS COMPILE_OPTIONS
               INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES
               INTERFACE_COMPILE_DEFINITIONS INTERFACE_COMPILE_OPTIONS)
    get_target_property(v ${target} ${prop})
    if(v)
      set_property(TARGET ${copy} PROPERTY ${prop} "${v}")
    endif()
  endforeach()
  foreach(prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
    get_target_property(v ${target} ${prop})
    if(v)
      _lvi_nomalloc_map(v ${v})
      set_property(TARGET ${copy} PROPERTY ${prop} "${v}")
    endif()
  endforeach()
  target_compile_definitions(${copy} PUBLIC EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(${copy} PUBLIC -UNDEBUG)
  # The copy's own sources at -O1 in Release (after -O3, so it wins), like the tests' sources:
  # these copies serve only the allocation tests, which count allocations, not time, and an
  # optimiser removes heap allocations (unused pairs) rather than adds them, so -O1 hides none
  # that -O3 makes. At -O3 they were about a tenth of a fresh build's compile time.
  target_compile_options(${copy} PRIVATE $<$<CONFIG:Release>:-O1>)
endfunction()

# lvi_add_alloc_gtest(<name> SOURCES ... LIBS ...)
#   An allocation test: lvi_add_gtest plus the malloc-level counter (tests/common/malloc_counter.cc)
#   linked into the executable. LIBS should be _nomalloc copies (tests/common/no_heap.h checks).
function(lvi_add_alloc_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  lvi_add_gtest(${name} SOURCES ${ARG_SOURCES} ${LVI_SOURCE_DIR}/tests/common/malloc_counter.cc
                LIBS ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${LVI_SOURCE_DIR})
endfunction()
