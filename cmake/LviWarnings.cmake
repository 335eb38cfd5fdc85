# Warnings for project targets only; dependencies are included as SYSTEM so their
# headers never break a -Werror build.
add_library(lvi_warnings INTERFACE)
target_compile_options(lvi_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2)
if(LVI_WERROR)
  # lcm-gen's decode() reads its hash through an out-parameter that GCC 12 flags as
  # maybe-uninitialized once inlined into our code (the SYSTEM include does not cover
  # inlined diagnostics). It stays a warning, not an error.
  target_compile_options(lvi_warnings INTERFACE -Werror -Wno-error=maybe-uninitialized)
endif()
