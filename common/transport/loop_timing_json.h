#pragma once
// The one JSON form of a loop's hop breakdown (common/transport/loop_timing.h), as lvi_controller
// and lvi_logger print it under "hops_us": every hop and sum with count, p50, p99, max and mean
// in microseconds, and the chain counts (state_queue and state_pickup only from a reader that
// split state_transit: LoopTimer::OnStateRead).
#include <nlohmann/json.hpp>

#include "common/transport/loop_timing.h"

namespace lvi::transport {

inline nlohmann::json HopJson(const HopPercentiles& p) {
  return {{"count", p.count}, {"p50", p.p50}, {"p99", p.p99}, {"max", p.max}, {"mean", p.mean}};
}

inline nlohmann::json LoopTimingJson(const LoopTimingSummary& s) {
  nlohmann::json j;
  for (int h = 0; h < kHopCount; ++h) j[ToString(static_cast<Hop>(h))] = HopJson(s.hops[static_cast<size_t>(h)]);
  j["command_send"] = HopJson(s.command_send);
  j["tick_work"] = HopJson(s.tick_work);
  j["latency"] = HopJson(s.latency);
  j["round"] = HopJson(s.round);
  j["state_send"] = HopJson(s.state_send);
  j["transit_both_ways"] = HopJson(s.transit_both_ways);
  if (s.state_queue.count > 0 || s.state_reads_unsplit > 0) {  // a reader with OnStateRead
    j["state_queue"] = HopJson(s.state_queue);
    j["state_pickup"] = HopJson(s.state_pickup);
    j["state_pickup_woken"] = HopJson(s.state_pickup_woken);
    j["state_reads_unsplit"] = s.state_reads_unsplit;
  }
  j["chains"] = s.chains;
  j["incomplete"] = s.incomplete;
  j["out_of_order"] = s.out_of_order;
  return j;
}

}  // namespace lvi::transport
