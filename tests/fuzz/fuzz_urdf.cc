// Fuzz target: the URDF loader (urdfdom + tinyxml2 + the lvictl extras), then what lvi_plant and
// lvi_controller do with an accepted model: Data, gravity and dynamics at q = 0, and the Bullet
// plant built from it. Only ModelError / PlantError may come out.
#include <string>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    const lvi::model::Model m = lvi::model::LoadUrdfString(xml);
    if (m.nq > 64) return 0;  // sizes beyond any arm: not interesting, only slow
    lvi::model::Data d(m);
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(m.nq);
    lvi::model::ComputeGravity(m, d, q);
    lvi::model::ComputeMassMatrix(m, d, q);
    lvi::plant::BulletPlant plant(m);
  } catch (const lvi::model::ModelError&) {
  } catch (const lvi::plant::PlantError&) {
  }
  return 0;
}
