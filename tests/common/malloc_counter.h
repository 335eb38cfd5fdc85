#pragma once
// A malloc-level heap counter for the allocation tests (malloc_counter.cc).
//
// Linking malloc_counter.cc into a test executable interposes malloc, calloc, realloc, free,
// aligned_alloc, memalign, posix_memalign, valloc, pvalloc (forwarding to glibc's __libc_*)
// and replaces every global operator new/delete (forwarding to malloc/free). Everything that
// takes heap memory in the process ends in one of them: Eigen (aligned_malloc -> malloc),
// Bullet (btAlignedAlloc -> malloc), the C++ library (operator new) and glibc itself (it calls
// malloc through its PLT so that it can be replaced; glibc manual, "Replacing malloc").
// Not interposed: reallocarray (glibc forwards it to its internal realloc; nothing on the per-tick
// paths calls it) and memory that is not heap (mmap, stack).
//
// With LVI_ALLOC_ABORT=1 in the environment, the first allocation counted while armed calls
// abort(), so a debugger (`gdb -ex run --args TEST --gtest_filter=...`) or a core dump shows the
// call that allocated; tests that allocate on purpose (the counter's own checks) then abort too.
//
// It implements the alloc_counter.h interface (ArmAllocCounter / AllocCount), counting
// allocations at the malloc level instead of operator new only; link one of the two, never
// both.
#include "tests/common/alloc_counter.h"

namespace lvi::test {
long FreeCount();           // frees of a non-null pointer while armed
bool MallocIsInterposed();  // true when glibc's own allocations (strdup) reach the counter
}  // namespace lvi::test
