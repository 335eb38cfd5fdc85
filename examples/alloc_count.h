#pragma once
// Heap allocations counted at the malloc level (examples/alloc_count.cc, linked into embed_step
// only), the way lvictl's own allocation tests count them (tests/common/malloc_counter.h): malloc
// and its relatives and every global operator new are replaced, so Eigen, the C++ library and
// glibc's own allocations all reach the counter.
namespace example {
void ArmAllocCounter(bool on);  // arming resets the count
long AllocCount();              // allocations while armed
bool MallocIsInterposed();      // true when an allocation inside glibc (strdup) is counted
}  // namespace example
