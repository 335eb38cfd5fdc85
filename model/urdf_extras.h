#pragma once
// The parts of a URDF that urdfdom ignores, read with tinyxml2:
//   <transmission><joint name=J/><actuator>
//       <drake:rotor_inertia value=Jm/> <drake:gear_ratio value=G/>
//       <lvictl:viscous_friction value=B/> <lvictl:coulomb_friction positive=.. negative=../>
//   </actuator></transmission>
//   <joint name=J> ... <lvictl:limits acceleration=A/> </joint>
// Namespace prefixes are taken from the root element's xmlns declarations
// (http://drake.mit.edu, https://github.com/lvictl/lvictl); "drake" and "lvictl" are the
// defaults when undeclared. <mechanicalReduction> is the fallback for the gear ratio.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/arm_model.h"

namespace lvi::model {

struct UrdfExtras {
  std::vector<Actuator> actuators;  // per joint; defaults (Jm = 0, G = 1) where absent
  std::vector<bool> has_actuator;   // per joint
  Eigen::VectorXd qdd_max;          // per joint; +inf where absent
  std::vector<std::string> notes;   // what was ignored, one line each
};

// `joint_names` are the chain's moving joints in order. A transmission on a joint of the URDF
// that is not one of them (a fixed joint) is ignored with a line in `notes`. Throws ModelError
// on malformed XML, a non-numeric or out-of-range value (Jm < 0, G = 0, B < 0,
// acceleration <= 0), a transmission naming a joint the URDF does not have, or two
// transmissions for one joint.
UrdfExtras ReadUrdfExtras(const std::string& xml, const std::vector<std::string>& joint_names);

}  // namespace lvi::model
