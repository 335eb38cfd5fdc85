#pragma once
// Counts global operator new calls while armed (definitions in alloc_counter.cc, which
// replaces the global operator new/delete for the test binary that links it).
namespace lvi::test {
void ArmAllocCounter(bool on);
long AllocCount();
}  // namespace lvi::test
