// The one installer of the stop handler every long-running binary uses: SIGINT and SIGTERM call
// `handler` (which only sets the caller's stop flag). No SA_RESTART, so a blocking wait returns
// with EINTR and the loop sees the stop.
#pragma once

#include <csignal>

namespace lvi::cli {

inline void InstallStopSignals(void (*handler)(int)) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace lvi::cli
