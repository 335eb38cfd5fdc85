// lvictl.Model: the arm model (model/arm_model.h) from Python.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bindings.h"
#include "common/paths/paths.h"
#include "convert.h"
#include "model/arm_model.h"

namespace lvi::python {

namespace {

namespace fs = std::filesystem;

// A shipped arm by name (<data>/models/<name>/<name>.urdf) or a URDF path; FileMissing if absent.
std::string ResolveUrdf(const std::string& name_or_path) {
  const bool bare = name_or_path.find('/') == std::string::npos &&
                    fs::path(name_or_path).extension() != ".urdf";
  if (bare) {
    const std::string dir = paths::DataDir();
    const fs::path p = fs::path(dir) / "models" / name_or_path / (name_or_path + ".urdf");
    std::error_code ec;
    if (!dir.empty() && fs::is_regular_file(p, ec)) return p.string();
    std::string known;
    if (!dir.empty()) {
      std::vector<std::string> names;
      for (const auto& e : fs::directory_iterator(fs::path(dir) / "models", ec)) {
        if (fs::is_regular_file(e.path() / (e.path().filename().string() + ".urdf"), ec))
          names.push_back(e.path().filename().string());
      }
      std::sort(names.begin(), names.end());
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    }
    throw FileMissing("no shipped arm \"" + name_or_path + "\" (shipped: " +
                      (known.empty() ? "none found" : known) + "; or give a URDF path)");
  }
  std::error_code ec;
  if (!fs::is_regular_file(name_or_path, ec))
    throw FileMissing("cannot open URDF file \"" + name_or_path + "\"");
  return name_or_path;
}

// One model and its workspace; every call copies its inputs into q_/qd_ (resized only for a
// wrong length, which the model call then rejects).
class PyModel {
 public:
  explicit PyModel(const std::string& name_or_path)
      : model_(model::LoadUrdfFile(ResolveUrdf(name_or_path))), data_(model_) {
    q_.setZero(model_.nq);
    qd_.setZero(model_.nq);
    zero_.setZero(model_.nq);
  }

  const model::Model& model() const { return model_; }

  nb::dict Limits() const {
    nb::dict d;
    d["q_min"] = NewVector(model_.q_min);
    d["q_max"] = NewVector(model_.q_max);
    d["qd_max"] = NewVector(model_.qd_max);
    d["qdd_max"] = NewVector(model_.qdd_max);
    d["tau_max"] = NewVector(model_.tau_max);
    return d;
  }

  std::vector<std::string> Frames() const {
    std::vector<std::string> out;
    for (const auto& f : model_.frames) out.push_back(f.name);
    return out;
  }

  OutArray Position(const InArray& q, const std::string& frame) {
    const int id = Q(q, frame);
    model::ComputeKinematics(model_, data_, id, q_);
    return NewVector(data_.p.data(), 3);
  }
  OutArray Rotation(const InArray& q, const std::string& frame) {
    const int id = Q(q, frame);
    model::ComputeKinematics(model_, data_, id, q_);
    return NewMatrix(data_.R);
  }
  OutArray Jacobian(const InArray& q, const std::string& frame, bool pose) {
    const int id = Q(q, frame);
    model::ComputeKinematics(model_, data_, id, q_);
    return NewMatrix(pose ? data_.J_pose : data_.J);
  }
  OutArray JdotQd(const InArray& q, const InArray& qd, const std::string& frame, bool pose) {
    const int id = Q(q, frame);
    Qd(qd);
    model::ComputeAll(model_, data_, id, q_, qd_);
    return pose ? NewVector(data_.Jdot_qd_pose.data(), 6) : NewVector(data_.Jdot_qd.data(), 3);
  }
  OutArray MassMatrix(const InArray& q) {
    Q(q);
    model::ComputeMassMatrix(model_, data_, q_);
    return NewMatrix(data_.H);
  }
  OutArray Bias(const InArray& q, const InArray& qd) {
    Q(q);
    Qd(qd);
    model::InverseDynamics(model_, data_, q_, qd_, zero_, tau_);  // qdd = 0: c + g
    return NewVector(tau_);
  }
  OutArray Gravity(const InArray& q) {
    Q(q);
    model::ComputeGravity(model_, data_, q_);
    return NewVector(data_.g);
  }

 private:
  // The shape as far as a 1-D array goes; its length and values are checked by the model's
  // own model::CheckJointVector inside each call (lvi_model's messages).
  void Copy(const InArray& a, const char* what, Eigen::VectorXd& out) const {
    if (a.ndim() != 1)
      throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(model_.nq) +
                                  ",), got " + ShapeString(a));
    ToVector(a, -1, what, out);
  }
  void Q(const InArray& q) { Copy(q, "q", q_); }
  int Q(const InArray& q, const std::string& frame) {
    const int id = model_.FrameId(frame);
    Q(q);
    return id;
  }
  void Qd(const InArray& qd) { Copy(qd, "qd", qd_); }

  model::Model model_;
  model::Data data_;
  Eigen::VectorXd q_, qd_, zero_, tau_;
};

}  // namespace

void BindModel(nb::module_& m) {
  nb::class_<PyModel>(m, "Model",
      "An arm model (kinematics and dynamics) read from a URDF: a shipped arm by name "
      "(\"puma560\", \"panda\") or a path to a .urdf file. SI units; positions and Jacobians in "
      "the URDF base frame; joint order root to tip. Raises FileNotFoundError for a missing file "
      "or an unknown arm name, ValueError for a URDF the model cannot take.")
      .def(nb::init<const std::string&>(), nb::arg("name_or_path"))
      .def_prop_ro("name", [](const PyModel& p) { return p.model().name; }, "The URDF's robot name.")
      .def_prop_ro("nq", [](const PyModel& p) { return p.model().nq; }, "Number of (revolute) joints.")
      .def_prop_ro("joint_names", [](const PyModel& p) { return p.model().joint_names; },
                   "Joint names, root to tip.")
      .def_prop_ro("frames", &PyModel::Frames, "Frame names (every link, plus fixed children).")
      .def_prop_ro("limits", &PyModel::Limits,
                   "dict of float64 arrays (nq,): q_min, q_max (rad), qd_max (rad/s), qdd_max "
                   "(rad/s^2, inf where the URDF gives none), tau_max (N*m).")
      .def("position", &PyModel::Position, nb::arg("q"), nb::arg("frame"),
           "Position (3,) of `frame` in the base frame at joint positions q (nq,), m.")
      .def("rotation", &PyModel::Rotation, nb::arg("q"), nb::arg("frame"),
           "Rotation (3, 3) of `frame` in the base frame (columns = the frame's axes).")
      .def("jacobian", &PyModel::Jacobian, nb::arg("q"), nb::arg("frame"), nb::arg("pose") = false,
           "Position Jacobian (3, nq) of `frame`, m/rad; pose=True: (6, nq) with the linear rows "
           "first and the angular rows (rad/rad) after, base frame: [v; w] = J qd.")
      .def("jdot_qd", &PyModel::JdotQd, nb::arg("q"), nb::arg("qd"), nb::arg("frame"),
           nb::arg("pose") = false,
           "J'(q, qd) qd: (3,) m/s^2, or (6,) with pose=True (linear first).")
      .def("mass_matrix", &PyModel::MassMatrix, nb::arg("q"),
           "Joint-space inertia H(q) (nq, nq), kg*m^2, with the rotor inertia (armature) on its "
           "diagonal.")
      .def("bias", &PyModel::Bias, nb::arg("q"), nb::arg("qd"),
           "c(q, qd) + g(q) (nq,), N*m: the torque at zero acceleration.")
      .def("gravity", &PyModel::Gravity, nb::arg("q"), "Gravity torque g(q) (nq,), N*m.");
}

}  // namespace lvi::python
