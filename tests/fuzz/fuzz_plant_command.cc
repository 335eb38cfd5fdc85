// Fuzz target: the plant's command path exactly as lvi_plant runs it, with a key. Each input
// part is published on the command channel of an in-process LCM (memq://) twice: as it is
// (the MAC check drops it: too short, unsigned or a bad MAC, counted) and signed with the key
// when it is long enough (it passes the MAC and reaches the layout check, lcm-gen's decoder and
// CommandFilter: size, NaN/Inf, plant run, session, seq). Invariants checked: the handler never
// lets an exception out (handler_errors stays 0), the counters add up (every raw part is
// dropped by the MAC, every signed one is accepted, rejected or malformed), and the torque in
// force is always finite and of size n.
#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_lcm.h"
#include "tests/fuzz/fuzz_common.h"

namespace {
struct World {
  lvi::model::Model model = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
  lvi::plant::BulletPlant plant{model};
  lcm::LCM lcm{"memq://"};
};
World& W() {
  static World* w = new World();
  return *w;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  World& w = W();
  lvi::plant::CommandFilter filter(w.model.nq);
  lvi::wire::Key key{};
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(0xA5 ^ i);
  const lvi::wire::Authenticator auth(key);
  lvi::plant::PlantLcmAdapter adapter(w.lcm, w.plant.nq(), filter, auth, "FUZZ_STATE", "FUZZ_COMMAND", 1e300);
  const lvi::fuzz::Messages m = lvi::fuzz::Split(data, size);
  double t = 0.0;
  int64_t signed_parts = 0;
  std::vector<uint8_t> buf;
  for (const auto& p : m.parts) {
    adapter.set_now(t);
    w.lcm.publish("FUZZ_COMMAND", p.data(), static_cast<unsigned>(p.size()));
    w.lcm.handleTimeout(100);
    buf.assign(p.begin(), p.end());
    if (auth.Sign("FUZZ_COMMAND", buf.data(), static_cast<int>(buf.size()))) {
      ++signed_parts;
      w.lcm.publish("FUZZ_COMMAND", buf.data(), static_cast<unsigned>(buf.size()));
      w.lcm.handleTimeout(100);
    }
    filter.Update(t);
    t += 0.001;
  }
  const auto& ac = adapter.counters();
  const auto& fc = filter.counters();
  if (ac.handler_errors != 0) std::abort();
  const auto parts = static_cast<int64_t>(m.parts.size());
  if (ac.received != parts + signed_parts) std::abort();
  // A raw part carries a valid MAC only if it equals its own signed copy (never in practice);
  // then it is counted as authenticated, which the sum below still accounts for.
  if (ac.auth.ok + ac.auth.dropped() != ac.received) std::abort();
  if (ac.auth.ok < signed_parts) std::abort();
  // An accepted hello (FLAG_HELLO) is counted in `hellos`, not in `accepted`.
  if (fc.accepted + fc.hellos + fc.rejected + fc.malformed != ac.auth.ok) std::abort();
  if (filter.tau().size() != w.model.nq || !filter.tau().allFinite()) std::abort();
  return 0;
}
