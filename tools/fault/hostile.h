#pragma once
// lvi_fault hostile: a publisher without the key next to a running system (docs/SECURITY.md).
//
// It first listens for `capture_s` seconds and keeps copies of genuine state, command and status
// messages (raw bytes, as they were on the wire), then publishes for `duration_s` seconds at
// `rate_hz` messages per second, cycling through these kinds:
//   command channel: random bytes; truncated and bit-flipped copies of a genuine command; a copy
//     whose seq jumps far ahead (re-encoded, MAC left as it was); NaN torques; a wrong joint
//     count; a copy under another session id; well-formed commands with a zero MAC (a keyless
//     controller); byte-exact replays of the newest and of old genuine commands (these carry a
//     valid MAC: the plant's session/seq rules must reject them);
//   state channel: byte-exact replays of genuine states (valid MAC, old seq); forged states
//     (q moved, seq far ahead, MAC left as it was); random bytes;
//   status channel: forged statuses with a seq near INT64_MAX (to overflow loss counters);
//     replays of genuine statuses.
// With `flood_only` it sends only random command-sized bytes (the load measurement).
// Prints one JSON line: {"hostile": {"sent": {kind: count}, "captured": {...}, ...}}.
#include <cstdint>
#include <string>

namespace lvi::tools {

struct HostileOptions {
  std::string lcm_url;
  std::string state_channel, command_channel, status_channel;
  double capture_s = 0.5;
  double duration_s = 4.0;
  double rate_hz = 2000.0;
  uint64_t seed = 1;
  bool flood_only = false;
};

// Throws std::runtime_error on setup errors (LCM URL, options).
int RunHostile(const HostileOptions& options);

}  // namespace lvi::tools
