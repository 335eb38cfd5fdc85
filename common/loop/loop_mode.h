#pragma once
// How a loop paces itself: the one mode enum of the controller's loop (controller/main/
// control_loop.h) and the plant's (plant/plant_loop.h), and its names ("lockstep", "realtime")
// as the --mode flags, config/plant.toml and the run summaries spell them.
//   kLockstep  the plant steps once per command; the controller ticks once per state
//   kRealtime  each side runs at its own fixed rate on CLOCK_MONOTONIC
#include <string_view>

namespace lvi {

enum class LoopMode { kLockstep, kRealtime };

inline const char* ToString(LoopMode m) {
  switch (m) {
    case LoopMode::kLockstep: return "lockstep";
    case LoopMode::kRealtime: return "realtime";
  }
  return "unknown";
}

// "lockstep" or "realtime" into *out; false (and *out unchanged) for anything else.
inline bool ParseLoopMode(std::string_view name, LoopMode* out) {
  if (name == "lockstep") *out = LoopMode::kLockstep;
  else if (name == "realtime") *out = LoopMode::kRealtime;
  else return false;
  return true;
}

}  // namespace lvi
