#pragma once
// Default LCM channel names. Every binary takes --*-channel flags that default to these.
namespace lvi {
inline constexpr const char* kStateChannel = "PUMA560_STATE";
inline constexpr const char* kCommandChannel = "PUMA560_COMMAND";
inline constexpr const char* kStatusChannel = "PUMA560_CONTROL_STATUS";
}  // namespace lvi
