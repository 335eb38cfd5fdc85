#pragma once
// Counts calls of the global operator new while armed (replaced in alloc_counter.cc; a separate
// translation unit, so GCC does not see malloc/free pairs it would call mismatched).
namespace lvi::test {
void ArmAllocCounter(bool on);  // on: reset the count and start counting
long AllocCount();
}  // namespace lvi::test
