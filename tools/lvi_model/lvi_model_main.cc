// lvi_model --urdf FILE --frame NAME --q a,b,... [--qd a,b,...]
// Prints one JSON object: p, R (rows), J (rows), J_pose (rows), Jdot_qd, Jdot_qd_pose,
// H (rows), c, g, cond_H (2-norm), nq, frame, joints (name, type, limits; an infinite limit is
// null), notes (what the loader ignored).
// Any error: one line on stderr, exit status 2 (lvi::cli::RunMain).
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "common/paths/paths.h"
#include "common/cli/parse_list.h"
#include "common/cli/run_main.h"
#include "model/arm_model.h"

namespace lvi::tools {
namespace {

nlohmann::json Rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json List(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

Eigen::VectorXd Vector(const std::string& text, const std::string& flag, int n) {
  if (text.empty()) return Eigen::VectorXd::Zero(n);
  const std::vector<double> v = cli::ParseList(text, flag);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// Name, type and limits of each joint (rad or m; an infinite limit dumps as null).
nlohmann::json Joints(const model::Model& m) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < m.nq; ++i) {
    const bool prismatic = m.joint_type[static_cast<std::size_t>(i)] == model::JointType::kPrismatic;
    out.push_back({{"name", m.joint_names[static_cast<std::size_t>(i)]},
                   {"type", prismatic ? "prismatic" : "revolute"},
                   {"q_min", m.q_min[i]},
                   {"q_max", m.q_max[i]},
                   {"qd_max", m.qd_max[i]},
                   {"qdd_max", m.qdd_max[i]},
                   {"tau_max", m.tau_max[i]},
                   {"armature", m.armature[i]}});
  }
  return out;
}

}  // namespace
}  // namespace lvi::tools

int main(int argc, char** argv) {
  CLI::App app{
      "Evaluate the arm model at one state and print one JSON object with p, R (rows), J (rows), "
      "J_pose (6 x n rows: linear then angular), Jdot_qd, Jdot_qd_pose, H (rows), c, g and "
      "cond_H (2-norm condition number of H) for any link (--frame), each joint's name, type and "
      "limits (null = none) and the loader's notes. Units: SI; positions, "
      "rotations and Jacobians in the URDF base frame; H includes the rotor inertia G^2 Jm.",
      "lvi_model"};
  std::string urdf = lvi::paths::DefaultUrdf();
  std::string frame = "wrist_center";
  std::string q_text, qd_text;
  app.add_option("--urdf", urdf, "robot description (URDF)")->capture_default_str();
  app.add_option("--frame", frame, "link (frame) whose p, R, J, J_pose and Jdot*qd are printed")
      ->capture_default_str();
  app.add_option("--q", q_text,
                 "joint positions, rad (m for a prismatic joint), comma-separated (default: zeros)")
      ->allow_extra_args(false);
  app.add_option("--qd", qd_text,
                 "joint velocities, rad/s (m/s for a prismatic joint), comma-separated "
                 "(default: zeros)")
      ->allow_extra_args(false);
  return lvi::cli::RunMain(app, argc, argv, [&] {
    using lvi::tools::List;
    using lvi::tools::Rows;
    const lvi::model::Model m = lvi::model::LoadUrdfFile(urdf);
    const int frame_id = m.FrameId(frame);
    const Eigen::VectorXd q = lvi::tools::Vector(q_text, "--q", m.nq);
    const Eigen::VectorXd qd = lvi::tools::Vector(qd_text, "--qd", m.nq);
    lvi::model::Data d(m);
    lvi::model::ComputeAll(m, d, frame_id, q, qd);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.H);
    const Eigen::VectorXd& s = svd.singularValues();

    nlohmann::json out;
    out["nq"] = m.nq;
    out["frame"] = frame;
    out["p"] = List(d.p);
    out["R"] = Rows(d.R);
    out["J"] = Rows(d.J);
    out["J_pose"] = Rows(d.J_pose);
    out["Jdot_qd"] = List(d.Jdot_qd);
    out["Jdot_qd_pose"] = List(d.Jdot_qd_pose);
    out["H"] = Rows(d.H);
    out["c"] = List(d.c);
    out["g"] = List(d.g);
    out["cond_H"] = s[0] / s[s.size() - 1];
    out["joints"] = lvi::tools::Joints(m);
    out["notes"] = m.notes;
    std::cout << out.dump() << "\n";
    return 0;
  });
}
