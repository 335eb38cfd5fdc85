// The one set of clock helpers every process uses (no other file calls clock_gettime directly).
// Monotonic time for deadlines and latency, real time only for the utime stamps in messages
// (LCM's convention: microseconds since the Unix epoch). Header-only, no allocation.
#pragma once

#include <cerrno>
#include <cstdint>
#include <ctime>

namespace lvi::clock {

inline constexpr int64_t kNsPerS = 1000000000LL;

inline int64_t ReadNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

// CLOCK_MONOTONIC in nanoseconds (std::chrono::steady_clock's epoch on Linux/libstdc++).
inline int64_t MonotonicNs() { return ReadNs(CLOCK_MONOTONIC); }
// CLOCK_MONOTONIC in seconds.
inline double MonotonicS() { return 1e-9 * static_cast<double>(MonotonicNs()); }
// CLOCK_REALTIME in microseconds since the epoch: the utime field of every message.
inline int64_t WallUs() { return ReadNs(CLOCK_REALTIME) / 1000; }
// This thread's CPU time in nanoseconds (the solver's time cap: immune to preemption).
inline int64_t ThreadCpuNs() { return ReadNs(CLOCK_THREAD_CPUTIME_ID); }

inline timespec ToTimespec(int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

// Sleeps until the absolute CLOCK_MONOTONIC time abs_ns. A signal ends the sleep early when
// stop() is true (the caller's stop flag); otherwise the sleep resumes. Returns false if it
// returned early because of stop().
template <class StopFn>
bool SleepUntilNs(int64_t abs_ns, StopFn&& stop) {
  const timespec ts = ToTimespec(abs_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (stop()) return false;
  }
  return true;
}
inline void SleepUntilNs(int64_t abs_ns) {
  SleepUntilNs(abs_ns, [] { return false; });
}

}  // namespace lvi::clock
