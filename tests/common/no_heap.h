#pragma once
// Runs a callable with the heap forbidden twice over: the malloc-level counter armed
// (malloc_counter.cc, linked into the test) and Eigen's runtime guard switched off
// (Eigen::internal::set_is_malloc_allowed(false): any Eigen heap allocation aborts with
// "heap allocation is forbidden"). The guard is live only in code compiled with
// EIGEN_RUNTIME_NO_MALLOC and without NDEBUG: the <lib>_nomalloc copies of the libraries
// (cmake/LviTestHelpers.cmake) carry both as PUBLIC flags, so a test that includes this header
// without linking them does not compile.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "no_heap.h: link the *_nomalloc library copies (they define EIGEN_RUNTIME_NO_MALLOC)"
#endif
#ifdef NDEBUG
#error "no_heap.h: Eigen's guard is an eigen_assert and needs -UNDEBUG (the *_nomalloc copies add it)"
#endif

#include <Eigen/Core>

#include "tests/common/malloc_counter.h"

namespace lvi::test {

struct HeapUse {
  long allocs = 0;  // malloc-family calls, operator new included
  long frees = 0;   // free of a non-null pointer
};

template <class F>
HeapUse NoHeap(F&& f) {
  ArmAllocCounter(true);
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  ArmAllocCounter(false);
  return HeapUse{AllocCount(), FreeCount()};
}

}  // namespace lvi::test
