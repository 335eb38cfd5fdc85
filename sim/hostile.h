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
#include <deque>
#include <random>
#include <string>
#include <vector>

namespace lvi::tools {

// The message generator behind `lvi_fault hostile`, also used in-process by the tests
// (tests/integration/auth_memq_test.cc). Give it genuine traffic with Capture*(), then take
// hostile messages with Next(). Deterministic for a seed and the same captured bytes.
class HostileGenerator {
 public:
  using Bytes = std::vector<uint8_t>;
  HostileGenerator(std::string state_channel, std::string command_channel,
                   std::string status_channel, uint64_t seed, bool flood_only = false);

  void CaptureState(const void* data, int len);
  void CaptureCommand(const void* data, int len);
  void CaptureStatus(const void* data, int len);

  // The next hostile message and its channel and kind; false (nothing to send) when the kind
  // in turn has nothing captured to build on (counted in skipped()).
  bool Next(std::string* channel, Bytes* out, std::string* kind);

  const std::vector<std::string>& kinds() const { return kinds_; }
  int64_t captured_states() const { return states_.count; }
  int64_t captured_commands() const { return commands_.count; }
  int64_t captured_statuses() const { return statuses_.count; }

 private:
  struct Captured {
    std::deque<Bytes> old;  // the first kKeep messages
    Bytes newest;
    int64_t count = 0;
    static constexpr size_t kKeep = 64;
    void Add(const void* data, int len);
  };
  Bytes RandomBytes(size_t n);
  std::string state_ch_, command_ch_, status_ch_;
  std::mt19937_64 rng_;
  std::vector<std::string> kinds_;
  size_t next_ = 0;
  Captured states_, commands_, statuses_;
};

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
