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

# lvi_cli_opt: a command-line tool's own sources (argument parsing, JSON, files) at -O1 in
# Release (after -O3, so it wins), as the tests' sources are: they compile in about three
# quarters of the time. The libraries they call keep the build type's flags, so no solve, step
# or timing they report changes. Linked by tools whose own code is not on a timed path; not by
# lvi_controller, lvi_plant, lvi_logger (real-time loops) or lvi_sim (timed against Python's
# simulate in bench/python).
add_library(lvi_cli_opt INTERFACE)
target_compile_options(lvi_cli_opt INTERFACE $<$<CONFIG:Release>:-O1>)
