#pragma once
// Default LCM channel names. Every binary takes --*-channel flags that default to these.
namespace lvi {
inline constexpr const char* kStateChannel = "LVI_STATE";
inline constexpr const char* kCommandChannel = "LVI_COMMAND";
inline constexpr const char* kStatusChannel = "LVI_CONTROL_STATUS";
inline constexpr const char* kTargetChannel = "LVI_TARGET";  // task_target_t
}  // namespace lvi
