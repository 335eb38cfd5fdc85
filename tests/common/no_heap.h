#pragma once
// Runs a callable with the malloc-level counter armed (malloc_counter.cc, linked into the test by
// lvi_add_alloc_gtest) and returns what it counted: every malloc-family call and every operator
// new in the process while f runs, the libraries' code included (Eigen allocates through malloc,
// not operator new). The libraries are the ones that ship (Release flags), not test copies.
// LVI_ALLOC_ABORT=1 in the environment makes the first counted allocation abort(), so a
// debugger or a core dump shows where it happened (tests/common/malloc_counter.h).
#include "tests/common/malloc_counter.h"

namespace lvi::test {

struct HeapUse {
  long allocs = 0;  // malloc-family calls, operator new included
  long frees = 0;   // free of a non-null pointer
};

template <class F>
HeapUse NoHeap(F&& f) {
  ArmAllocCounter(true);
  f();
  ArmAllocCounter(false);
  return HeapUse{AllocCount(), FreeCount()};
}

}  // namespace lvi::test
