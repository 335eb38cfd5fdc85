// lvictl.Scenario, lvictl.scheme_qp and the simulator behind lvictl.simulate (lvictl/__init__.py
// wraps _simulate into a Run).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include "bind_qp.h"
#include "bindings.h"
#include "common/paths/paths.h"
#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "convert.h"
#include "metrics/run_metrics.h"
#include "sim/sim_runner.h"

namespace lvi::python {

namespace {

namespace fs = std::filesystem;
using control::Scenario;

Scenario LoadScenario(const std::string& name_or_path) {
  const std::string path = paths::ResolveScenario(name_or_path);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw FileMissing("scenario " + path + ": cannot open file");
  return control::LoadScenarioFile(path);
}

Eigen::Vector3d Vec3(const InArray& a, const char* what) {
  Eigen::VectorXd v;
  ToVector(a, 3, what, v);
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(v[i])) throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] is not finite");
  return v;
}

// The controller a scheme_qp call uses, kept while the scenario and scheme stay the same.
nb::dict SchemeQp(const Scenario& scenario, const std::string& scheme, const InArray& q,
                  const InArray& qd, double t) {
  if (!control::IsKnownScheme(scheme))
    throw std::invalid_argument("scheme: " + control::UnknownSchemeMessage(scheme));
  if (!std::isfinite(t)) throw std::invalid_argument("t: expected a finite task time, got " + std::to_string(t));
  Scenario s = scenario;
  s.scheme = scheme;
  control::Controller controller(s);
  Eigen::VectorXd qv, qdv;
  ToVector(q, controller.num_joints(), "q", qv);
  ToVector(qd, controller.num_joints(), "qd", qdv);
  const qp::QpProblem& p = controller.SchemeQp(qv, qdv, t);
  nb::dict d;
  d["W"] = NewMatrix(p.W);
  d["b"] = NewVector(p.b);
  d["J"] = NewMatrix(p.J);
  d["d"] = NewVector(p.d);
  d["lower"] = NewVector(p.xi_lower);
  d["upper"] = NewVector(p.xi_upper);
  d["A"] = NewMatrix(p.A);
  d["a_lower"] = NewVector(p.a_lower);
  d["a_upper"] = NewVector(p.a_upper);
  return d;
}

// The per-tick rows of one run in memory, one column per column of ticks.csv (the names and
// order of tools::WriteCsvHeader): the values ticks.csv would hold, at full precision, with NaN
// where the CSV has an empty field (a missing count, a non-finite value). Filled from the loop's
// thread without the GIL; ToDict makes the NumPy arrays afterwards, with the GIL.
class TickColumns {
 public:
  // rows: the expected row count (storage reserved once the joint count is known).
  explicit TickColumns(size_t rows) : reserve_(rows) {}

  void Add(const tools::TickRow& r) {
    if (names_.empty()) Init(static_cast<int>(r.q.size()));
    // One row of ncols values, appended in column order (the status column's slot unused).
    const size_t ncols = names_.size(), at = values_.size();
    values_.resize(at + ncols);
    double* out = values_.data() + at;
    size_t c = 0;
    auto put = [&](double v) { out[c++] = std::isfinite(v) ? v : kNaN; };
    auto count = [&](int64_t v) { put(v >= 0 ? static_cast<double>(v) : kNaN); };
    put(r.t_s);
    put(r.controller_t_s);
    count(r.command_seq);
    count(r.state_seq);
    for (double v : {r.period_us, r.latency_us, r.compute_us, r.solve_us}) put(v);
    count(r.iterations);
    status_codes_.push_back(StatusCode(r.solver_status));
    out[c++] = kNaN;  // solver_status: a text column
    put(r.kkt_residual);
    count(r.fallback);
    put(r.ee_error_m);
    count(r.deadline_misses);
    for (const auto* v : {&r.q, &r.qd, &r.qdd, &r.tau_cmd}) {
      const size_t have = std::min(v->size(), static_cast<size_t>(n_));
      for (size_t i = 0; i < static_cast<size_t>(n_) && c < ncols; ++i) put(i < have ? (*v)[i] : kNaN);
    }
    for (double v : r.ref_m) {
      if (c < ncols) put(v);
      else ++c;
    }
    if (c != ncols) {  // WriteCsvRow gained a field this mirror does not know
      throw std::logic_error("ticks: " + std::to_string(c) + " values for " + std::to_string(ncols) + " columns");
    }
    ++rows_;
  }

  // {column: float64 array}, solver_status as an array of str, in the CSV's column order; n
  // joints for the header when no row came.
  nb::dict ToDict(int n) {
    if (names_.empty()) Init(n);
    nb::dict d;
    std::vector<double> column;
    for (size_t c = 0; c < names_.size(); ++c) {
      if (names_[c] == kStatusColumn) {
        nb::module_ np = nb::module_::import_("numpy");
        nb::list names;
        for (const auto& s : status_names_) names.append(nb::str(s.c_str()));
        std::vector<double> codes(status_codes_.begin(), status_codes_.end());
        nb::object index = NewVector(codes.data(), static_cast<long>(codes.size())).obj.attr("astype")(np.attr("intp"));
        d[names_[c].c_str()] = np.attr("array")(names, nb::arg("dtype") = "str")[index];
      } else {
        column.resize(rows_);
        for (size_t k = 0; k < rows_; ++k) column[k] = values_[k * names_.size() + c];
        d[names_[c].c_str()] = NewVector(column.data(), static_cast<long>(rows_)).obj;
      }
    }
    return d;
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  static constexpr const char* kStatusColumn = "solver_status";
  static constexpr size_t kStatusIndex = 9;  // Add's order: the 10th field of WriteCsvRow

  void Init(int n) {
    n_ = n;
    std::ostringstream header;
    tools::WriteCsvHeader(header, n);
    std::string line = header.str();
    if (!line.empty() && line.back() == '\n') line.pop_back();
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) names_.push_back(f);
    if (names_.size() <= kStatusIndex || names_[kStatusIndex] != kStatusColumn)
      throw std::logic_error("ticks: the CSV header moved its solver_status column");
    values_.reserve(reserve_ * names_.size());
    status_codes_.reserve(reserve_);
  }

  int StatusCode(const std::string& s) {
    for (size_t i = 0; i < status_names_.size(); ++i)
      if (status_names_[i] == s) return static_cast<int>(i);
    status_names_.push_back(s);
    return static_cast<int>(status_names_.size() - 1);
  }

  size_t reserve_;
  int n_ = 0;
  std::vector<std::string> names_;
  size_t rows_ = 0;
  std::vector<double> values_;  // rows_ rows of names_.size() values, row after row
  std::vector<std::string> status_names_;
  std::vector<int> status_codes_;
};

// One lvi_sim run in process (kDirect, as lvi_sim's default). Returns (summary JSON text,
// completed, wall_s, ticks: {column: array} as TickColumns::ToDict). The GIL is released for
// the loop; the scenario is copied first.
std::tuple<std::string, bool, double, nb::dict> Simulate(const Scenario& scenario, const std::optional<std::string>& scheme,
                                               std::optional<double> rate, std::optional<double> until,
                                               const std::string& csv_path, const std::string& event_log_path,
                                               bool measure_timing) {
  tools::SimSettings s;
  if (scheme) {
    if (!control::IsKnownScheme(*scheme))
      throw std::invalid_argument("--scheme: " + control::UnknownSchemeMessage(*scheme));
    s.scheme = *scheme;
  }
  if (rate) {
    if (!(*rate >= 1.0 && *rate <= 10000.0))
      throw std::invalid_argument("rate: expected a rate in [1, 10000] Hz, got " + std::to_string(*rate));
    s.rate_hz = *rate;
  }
  if (until) {
    if (!(*until > 0.0) || !std::isfinite(*until))
      throw std::invalid_argument("until: expected a finite time > 0 s, got " + std::to_string(*until));
    s.stop_time = *until;
  }
  s.csv_path = csv_path;
  s.event_log_path = event_log_path;
  s.measure_timing = measure_timing;
  const Scenario copy = scenario;
  const double planned = (s.stop_time > 0.0 ? s.stop_time : copy.total_time()) *
                         (s.rate_hz > 0.0 ? s.rate_hz : copy.rate_hz);
  const size_t reserve = std::isfinite(planned) && planned > 0.0 && planned < 1e8
                             ? static_cast<size_t>(planned) + 2 : 0;
  TickColumns ticks(reserve);
  s.row_sink = [&ticks](const tools::TickRow& row) { ticks.Add(row); };
  tools::SimResult r;
  {
    nb::gil_scoped_release release;
    r = tools::RunSim(copy, s);
  }
  return {r.summary.dump(2), r.completed, r.wall_s, ticks.ToDict(static_cast<int>(copy.q0.size()))};
}

}  // namespace

void BindControl(nb::module_& m) {
  nb::class_<control::Gains>(m, "Gains", "The scenario's [gains] (controller/control/scenario.h).")
      .def_rw("task_kp", &control::Gains::task_kp, "1/s^2, acceleration-level task feedback.")
      .def_rw("task_kd", &control::Gains::task_kd, "1/s, acceleration-level task feedback.")
      .def_rw("velocity_task_kp", &control::Gains::velocity_task_kp, "1/s, velocity-level task feedback.")
      .def_rw("joint_kp", &control::Gains::joint_kp, "1/s^2, joint-space feedback.")
      .def_rw("joint_kd", &control::Gains::joint_kd, "1/s, joint-space feedback.")
      .def_rw("hold_kd", &control::Gains::hold_kd, "1/s, fallback hold.")
      .def_rw("self_motion_damping", &control::Gains::self_motion_damping, "1/s.");

  nb::class_<Scenario>(m, "Scenario",
      "A scenario (scenarios/*.toml, docs/SCENARIOS.md): a shipped one by name (\"paper\") or a "
      "TOML file. Its fields are readable and settable; simulate() checks them all (q0's size, "
      "limits, frame) before it runs. FileNotFoundError for a missing file, ValueError for a bad "
      "one (lvi_sim's one-line message).")
      .def(nb::init<>(), "The defaults of an empty scenario file (PUMA560, no motion).")
      .def("__init__", [](Scenario* self, const std::string& name) { new (self) Scenario(LoadScenario(name)); },
           nb::arg("name_or_path"))
      .def_static("from_toml", [](const std::string& text, const std::string& base_dir) {
                    return control::ParseScenario(text, base_dir);
                  }, nb::arg("text"), nb::arg("base_dir") = ".",
                  "A scenario from TOML text (relative paths from base_dir).")
      .def("copy", [](const Scenario& s) { return Scenario(s); }, "An independent copy.")
      .def_rw("name", &Scenario::name)
      .def_ro("source_path", &Scenario::source_path, "The file it came from (\"\" for text).")
      .def_rw("urdf", &Scenario::urdf, "Path of the URDF (resolved).")
      .def_rw("frame", &Scenario::frame, "The task frame (default wrist_center).")
      .def_rw("task_type", &Scenario::task_type, "\"position\", \"orientation\" or \"pose\".")
      .def_prop_rw("task_rotation", [](const Scenario& s) { return nb::cast(NewVector(s.task_rotation)); },
                   [](Scenario& s, const InArray& a) { s.task_rotation = Vec3(a, "task_rotation"); },
                   "[task] rotation (3,), rad (axis * angle over the task).")
      .def_prop_rw("q0", [](const Scenario& s) { return nb::cast(NewVector(s.q0.data(), static_cast<long>(s.q0.size()))); },
                   [](Scenario& s, const InArray& a) {
                     Eigen::VectorXd v;
                     ToVector(a, -1, "q0", v);
                     for (long i = 0; i < v.size(); ++i)
                       if (!std::isfinite(v[i])) throw std::invalid_argument("q0[" + std::to_string(i) + "] is not finite");
                     s.q0.assign(v.data(), v.data() + v.size());
                   }, "Initial joint positions (nq,), rad.")
      .def_rw("line_start_fk", &Scenario::line_start_fk, "True: the line starts at FK(q0).")
      .def_prop_rw("line_start", [](const Scenario& s) { return nb::cast(NewVector(s.line_start)); },
                   [](Scenario& s, const InArray& a) { s.line_start = Vec3(a, "line_start"); },
                   "Start of the line (3,), m (when line_start_fk is False).")
      .def_prop_rw("line_delta", [](const Scenario& s) { return nb::cast(NewVector(s.line_delta)); },
                   [](Scenario& s, const InArray& a) { s.line_delta = Vec3(a, "line_delta"); },
                   "The line's displacement (3,), m.")
      .def_rw("duration", &Scenario::duration, "Task duration, s.")
      .def_rw("hold", &Scenario::hold, "Hold after the task, s.")
      .def_rw("rate_hz", &Scenario::rate_hz, "Control rate, Hz.")
      .def_prop_rw("scheme", [](const Scenario& s) { return s.scheme; },
                   [](Scenario& s, const std::string& v) {
                     if (!control::IsKnownScheme(v))
                       throw std::invalid_argument("scheme: " + control::UnknownSchemeMessage(v));
                     s.scheme = v;
                   }, "Scheme name (mtn, iwt, man, mke, mvn, conventional_mtn, pinv_man, pinv_mvn).")
      .def_rw("eta_p", &Scenario::eta_p, "Critical-zone fraction, eq. (9).")
      .def_rw("mu_p", &Scenario::mu_p, "eqs. (9), (22).")
      .def_rw("mu_v", &Scenario::mu_v, "eq. (10).")
      .def_rw("torque_rows", &Scenario::torque_rows, "[bounds] torque_rows.")
      .def_rw("gains", &Scenario::gains, "[gains] (a Gains, changed in place).")
      .def_prop_rw("solver_method", &ScenarioSolverMethod, &SetScenarioSolverMethod,
                   "[solver] method: \"active_set\", \"projection\" or \"network\".")
      .def_prop_ro("total_time", &Scenario::total_time, "duration + hold, s.")
      .def("limits", [](const Scenario& s) {
             const model::Model mm = control::LoadScenarioModel(s);
             nb::dict d;
             d["q_min"] = NewVector(mm.q_min);
             d["q_max"] = NewVector(mm.q_max);
             d["qd_max"] = NewVector(mm.qd_max);
             d["qdd_max"] = NewVector(mm.qdd_max);
             d["tau_max"] = NewVector(mm.tau_max);
             return d;
           },
           "The limits the controller uses: the URDF's with the scenario's [limits] overrides "
           "applied (absolutes, then scale factors), a dict like Model.limits.")
      .def("__repr__", [](const Scenario& s) {
        return "Scenario(name=" + s.name + ", scheme=" + s.scheme + ", duration=" + std::to_string(s.duration) + ")";
      });

  m.def("scheme_qp", &SchemeQp, nb::arg("scenario"), nb::arg("scheme"), nb::arg("q"), nb::arg("qd"),
        nb::arg("t"),
        "The QP the controller builds for `scheme` on `scenario` at joint state (q, qd) and task "
        "time t (s): a dict of float64 arrays W, b, J, d, lower, upper, A, a_lower, a_upper "
        "(A has 0 rows without [bounds] torque_rows or [obstacle]). Velocity-level schemes (mke, "
        "mvn, pinv_mvn): x = qd, without the controller's per-tick acceleration band.");
  m.def("_simulate", &Simulate, nb::arg("scenario"), nb::arg("scheme").none(), nb::arg("rate").none(),
        nb::arg("until").none(), nb::arg("csv_path"), nb::arg("event_log_path"), nb::arg("measure_timing"),
        "lvi_sim's in-process loop (use lvictl.simulate).");
}

}  // namespace lvi::python
