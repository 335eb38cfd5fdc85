// Fuzz target: the scenario path of lvi_controller: ParseScenario (toml++ and every key check),
// then, for a scenario that parses, the Controller built from it (URDF resolution and load,
// limit overrides, frame, scheme, q0 size). The only exceptions allowed out are the documented
// ones; anything else (or a crash) is a finding.
#include <stdexcept>
#include <string>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "model/arm_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lvi::control::Scenario sc;
  try {
    sc = lvi::control::ParseScenario(text, std::string(LVI_SOURCE_DIR) + "/scenarios", "fuzz.toml");
  } catch (const lvi::control::ScenarioError&) {
    return 0;
  }
  try {
    lvi::control::Controller c(sc);
    (void)c.num_joints();
  } catch (const lvi::control::ScenarioError&) {
  } catch (const lvi::model::ModelError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
