// Fuzz target: the controller's state path as lvi_controller's receive thread runs it: the
// layout check StateLayoutOk (controller/main/control_loop.h), lvi::joint_state_t::decode, then
// StateDecoder::Decode (size, NaN/Inf, plant run, seq order), on 1..4 messages per input. Invariants: Decode never throws, an accepted state has n finite
// q/qd, the counters add up.
#include <cmath>
#include <cstdlib>

#include "controller/control/controller.h"
#include "controller/lcm/controller_lcm.h"
#include "controller/main/control_loop.h"
#include "lvi/joint_state_t.hpp"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr int kJoints = 6;
  lvi::control::StateDecoder decoder(kJoints);
  lvi::control::JointState out;
  lvi::control::StateMeta meta;
  int64_t decoded = 0;
  const lvi::fuzz::Messages m = lvi::fuzz::Split(data, size);
  for (const auto& p : m.parts) {
    lvi::joint_state_t msg{};
    const int len = static_cast<int>(p.size());
    if (!lvi::control::StateLayoutOk(p.data(), len) || msg.decode(p.data(), 0, len) != len) continue;
    ++decoded;
    const lvi::control::StateCheck r = decoder.Decode(msg, out, meta);
    if (r == lvi::control::StateCheck::kAccepted) {
      if (out.q.size() != kJoints || out.qd.size() != kJoints) std::abort();
      if (!out.q.allFinite() || !out.qd.allFinite()) std::abort();
    }
  }
  const auto& c = decoder.counters();
  if (c.accepted + c.republished + c.rejected != decoded) std::abort();
  if (c.rejected != c.size + c.non_finite + c.duplicate + c.out_of_order + c.wrong_plant) std::abort();
  return 0;
}
