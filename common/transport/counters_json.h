#pragma once
// The one JSON form of a UdpmBus's receive counters (common/transport/udpm_bus.h), as the
// summaries of lvi_plant, lvi_controller and lvi_logger print it under "transport".
#include <nlohmann/json.hpp>

#include "common/transport/udpm_bus.h"

namespace lvi::transport {

inline nlohmann::json CountersJson(const RxCounters& c) {
  return {{"datagrams", c.datagrams},         {"delivered", c.delivered},
          {"other_channel", c.other_channel}, {"fragments_refused", c.fragments},
          {"truncated", c.truncated},         {"malformed", c.malformed},
          {"kernel_dropped", c.kernel_dropped}};
}

}  // namespace lvi::transport
