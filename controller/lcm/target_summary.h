#pragma once
// The target counters as the summaries print them (lvi_controller's and lvi_sim's "targets"):
//   {"received", "accepted", "reached", "given_up",
//    "rejected": {"unauthenticated", "malformed", "stale", "non_finite", "bad_limit",
//                 "unknown_frame", "out_of_order", "not_targets", "rotation"},
//    "reach_s": [s from arrival to reached, first 64], "reach_seq": [their seq], "max_reach_s"}
// "received" counts every target that reached Controller::SubmitTarget plus those the node
// dropped before it (unauthenticated, malformed, stale).
#include <algorithm>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "controller/control/controller.h"
#include "controller/lcm/controller_node.h"

namespace lvi::control {

inline nlohmann::json TargetCountsJson(const ControllerCounters& c, const NodeTargetCounters& node) {
  nlohmann::json rejected = {{"unauthenticated", node.unauthenticated},
                             {"malformed", node.malformed},
                             {"stale", node.stale}};
  for (int k = 1; k < static_cast<int>(TargetReject::kCount); ++k) {
    rejected[ToString(static_cast<TargetReject>(k))] = c.targets_rejected[static_cast<size_t>(k)];
  }
  nlohmann::json reach_s = nlohmann::json::array(), reach_seq = nlohmann::json::array();
  const int64_t listed = std::min<int64_t>(c.targets_reached, ControllerCounters::kReachTimes);
  for (int64_t k = 0; k < listed; ++k) {
    reach_s.push_back(c.reach_s[static_cast<size_t>(k)]);
    reach_seq.push_back(c.reach_seq[static_cast<size_t>(k)]);
  }
  const int64_t dropped = node.unauthenticated + node.malformed + node.stale;
  return {{"received", c.targets_received + dropped},
          {"accepted", c.targets_accepted},
          {"reached", c.targets_reached},
          {"given_up", c.targets_given_up},
          {"rejected", rejected},
          {"reach_s", reach_s},
          {"reach_seq", reach_seq},
          {"max_reach_s", c.max_reach_s}};
}

}  // namespace lvi::control
