// lvi::loop::ThreadFaults (common/loop/memory_lock.h), the "page_faults" of lvi_controller's and
// lvi_plant's summaries. The oracle is the kernel's demand paging: the first write to each page of
// a fresh anonymous mapping is one minor fault of the writing thread, so touching kPages pages
// must add at least kPages minor faults (and no major one: nothing is read from disk), and
// touching them again adds none of those.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>

#include <gtest/gtest.h>

#include "common/loop/memory_lock.h"

namespace lvi::loop {
namespace {

TEST(MemoryLock, ThreadFaultsCountsTheMinorFaultsOfFreshPages) {
  constexpr std::size_t kPages = 64;
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  void* map = mmap(nullptr, kPages * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(map, MAP_FAILED);
  volatile unsigned char* p = static_cast<volatile unsigned char*>(map);
  const PageFaults before = ThreadFaults();
  for (std::size_t i = 0; i < kPages; ++i) p[i * page] = 1;
  const PageFaults first = ThreadFaults() - before;
  for (std::size_t i = 0; i < kPages; ++i) p[i * page] = 2;
  const PageFaults again = ThreadFaults() - before - first;
  munmap(map, kPages * page);
  EXPECT_GE(first.minor, static_cast<int64_t>(kPages));
  EXPECT_LT(first.minor, static_cast<int64_t>(2 * kPages));  // the loop's own few, not a bogus count
  EXPECT_EQ(first.major, 0);
  EXPECT_LT(again.minor, static_cast<int64_t>(kPages) / 4);
}

}  // namespace
}  // namespace lvi::loop
