#pragma once
// Page faults and locked memory for the real-time loops (lvi_controller --mlockall, lvi_plant
// --mlockall): one place for the lock, the stack prefault and the fault count.
//   LockMemory   mlockall(MCL_CURRENT | MCL_FUTURE), then the calling thread's stack touched
//                kPrefaultStackBytes deep, so that neither a page the process has nor one it
//                maps later, nor the loop's stack, faults in the loop. Returns false (errno set,
//                nothing else changed) when the kernel refuses the lock (no CAP_IPC_LOCK and a
//                low RLIMIT_MEMLOCK): the caller warns in one line and runs pageable.
//   ThreadFaults the calling thread's minor and major page faults so far (getrusage
//                RUSAGE_THREAD; zeros if it fails). Two calls around a loop give its faults:
//                the summaries' "page_faults" {"minor", "major"}.
// Not for the per-tick path (each is a system call); neither allocates.
#include <sys/mman.h>
#include <sys/resource.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace lvi::loop {

// How deep LockMemory touches the stack: the loops' frames (Bullet's step, the LVI solve, the
// JSON summary at the end) stay well inside it.
constexpr std::size_t kPrefaultStackBytes = 256 * 1024;

// Touches kPrefaultStackBytes of the stack below the caller's frame, one write per 64 bytes
// (volatile: not optimised away). Not inlined, so the array is this frame's, below the caller's.
__attribute__((noinline)) inline void PrefaultStack() {
  [[maybe_unused]] volatile unsigned char stack[kPrefaultStackBytes];
  for (std::size_t i = 0; i < kPrefaultStackBytes; i += 64) stack[i] = 0;
}

inline bool LockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return false;
  PrefaultStack();
  return true;
}

struct PageFaults {
  int64_t minor = 0, major = 0;
};

inline PageFaults ThreadFaults() {
  rusage u;
  std::memset(&u, 0, sizeof u);
  if (getrusage(RUSAGE_THREAD, &u) != 0) return {};
  return {static_cast<int64_t>(u.ru_minflt), static_cast<int64_t>(u.ru_majflt)};
}

inline PageFaults operator-(PageFaults a, PageFaults b) { return {a.minor - b.minor, a.major - b.major}; }

}  // namespace lvi::loop
