// Fuzz target: lvi_plant's configuration file path: LoadConfigString (toml++, every key and
// range check), then the objects lvi_plant builds from an accepted config (BulletPlant with its
// settings, CommandFilter with the watchdog settings, Reset to q0/qd0). Only the documented
// exceptions may come out.
#include <string>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const lvi::model::Model model = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const std::string text(reinterpret_cast<const char*>(data), size);
  lvi::plant::PlantConfig cfg;
  try {
    lvi::plant::LoadConfigString(text, "fuzz.toml", cfg);
  } catch (const lvi::plant::ConfigError&) {
    return 0;
  }
  try {
    lvi::plant::BulletPlant plant(model, cfg.plant);
    lvi::plant::CommandFilter filter(model.nq, cfg.filter);
    Eigen::VectorXd q0 = cfg.q0.size() ? cfg.q0 : Eigen::VectorXd::Zero(model.nq);
    Eigen::VectorXd qd0 = cfg.qd0.size() ? cfg.qd0 : Eigen::VectorXd::Zero(model.nq);
    plant.Reset(q0, qd0);
  } catch (const lvi::plant::PlantError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
