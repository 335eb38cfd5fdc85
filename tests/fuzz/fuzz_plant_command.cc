// Fuzz target: the plant's command path exactly as lvi_plant runs it. Bytes are published on
// the command channel of an in-process LCM (memq://); PlantLcmAdapter's handler decodes them
// (malformed -> counted) and offers the command to CommandFilter (size, NaN/Inf, session, seq).
// Invariants checked: the handler never lets an exception out (handler_errors stays 0), the
// counters add up, and the torque in force is always finite and of size n.
#include <cmath>
#include <cstdlib>
#include <memory>

#include <lcm/lcm-cpp.hpp>

#include "controller/model/arm_model.h"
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
  lvi::plant::PlantLcmAdapter adapter(w.lcm, w.plant, filter, "FUZZ_STATE", "FUZZ_COMMAND", 1e300);
  const lvi::fuzz::Messages m = lvi::fuzz::Split(data, size);
  double t = 0.0;
  for (const auto& p : m.parts) {
    adapter.set_now(t);
    w.lcm.publish("FUZZ_COMMAND", p.data(), static_cast<unsigned>(p.size()));
    w.lcm.handleTimeout(100);
    filter.Update(t);
    t += 0.001;
  }
  const auto& ac = adapter.counters();
  const auto& fc = filter.counters();
  if (ac.handler_errors != 0) std::abort();
  if (ac.received != static_cast<int64_t>(m.parts.size())) std::abort();
  if (fc.accepted + fc.rejected + fc.malformed != ac.received) std::abort();
  if (filter.tau().size() != w.model.nq || !filter.tau().allFinite()) std::abort();
  return 0;
}
