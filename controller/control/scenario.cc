#include "controller/control/scenario.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <toml++/toml.h>

#include "common/config/toml_reader.h"
#include "common/paths/paths.h"

namespace lvi::control {
namespace {

namespace fs = std::filesystem;

using Parser = config::TomlReader;

[[noreturn]] void ThrowScenarioError(const std::string& message) { throw ScenarioError(message); }

Eigen::Vector3d Vector3(const Parser& P, const toml::node& node, const std::string& key) {
  const auto v = P.Numbers(node, key);
  if (v.size() != 3) P.Fail(key, "expected 3 numbers (m), got " + std::to_string(v.size()));
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

std::string ResolveUrdf(const std::string& path, const std::string& base_dir) {
  const fs::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  const fs::path local = fs::path(base_dir) / p;
  std::error_code ec;
  if (fs::exists(local, ec)) return local.lexically_normal().string();
  // Then the data directory (without one: relative to the working directory).
  const std::string& data = paths::DataDir();
  return (data.empty() ? p : fs::path(data) / p).lexically_normal().string();
}

void ParseLine(const Parser& P, const toml::table& t, Scenario& s) {
  bool have_delta = false;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "line." + key;
    if (key == "start") {
      if (node.is_string()) {
        const std::string v = P.String(node, full);
        if (v != "fk") P.Fail(full, "expected \"fk\" or 3 numbers, got \"" + v + "\"");
        s.line_start_fk = true;
      } else {
        s.line_start = Vector3(P, node, full);
        s.line_start_fk = false;
      }
    } else if (key == "delta") {
      s.line_delta = Vector3(P, node, full);
      have_delta = true;
    } else {
      P.Unknown(full, "start, delta");
    }
  }
  if (!have_delta) P.Fail("line.delta", "missing");
}

std::vector<Eigen::Vector3d> Vectors3(const Parser& P, const toml::node& node, const std::string& key) {
  const toml::array* a = node.as_array();
  if (a == nullptr || a->empty()) P.Fail(key, "expected a non-empty array of [x, y, z] arrays");
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < a->size(); ++i) {
    out.push_back(Vector3(P, *a->get(i), key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

void ParseWaypoints(const Parser& P, const toml::table& t, Scenario& s) {
  bool have_points = false, have_times = false;
  WaypointSpec& w = s.waypoints;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "waypoints." + key;
    if (key == "points") {
      w.points = Vectors3(P, node, full);
      have_points = true;
    } else if (key == "times") {
      w.times = P.Numbers(node, full);
      have_times = true;
    } else if (key == "rotations") {
      w.rotations = Vectors3(P, node, full);
    } else {
      P.Unknown(full, "points, times, rotations");
    }
  }
  if (!have_points) P.Fail("waypoints.points", "missing");
  if (!have_times) P.Fail("waypoints.times", "missing");
  if (w.times.size() != w.points.size()) {
    P.Fail("waypoints.times", "expected one time per point (" + std::to_string(w.points.size()) +
                                  "), got " + std::to_string(w.times.size()));
  }
  double last = 0.0;
  for (size_t i = 0; i < w.times.size(); ++i) {
    if (!(w.times[i] > last)) {
      P.Fail("waypoints.times", "expected times > 0 and strictly increasing, got " +
                                    Parser::Format(w.times[i]) + " after " + Parser::Format(last));
    }
    last = w.times[i];
  }
  if (!w.rotations.empty() && w.rotations.size() != w.points.size()) {
    P.Fail("waypoints.rotations", "expected one rotation per point (" +
                                      std::to_string(w.points.size()) + "), got " +
                                      std::to_string(w.rotations.size()));
  }
}

void ParseCircle(const Parser& P, const toml::table& t, Scenario& s) {
  bool have_center = false, have_normal = false, have_turns = false, have_period = false,
       have_ramp = false;
  CircleSpec& c = s.circle;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "circle." + key;
    if (key == "center") {
      c.center = Vector3(P, node, full);
      have_center = true;
    } else if (key == "normal") {
      c.normal = Vector3(P, node, full);
      if (!(c.normal.norm() > 1e-9)) P.Fail(full, "expected a non-zero vector");
      have_normal = true;
    } else if (key == "turns") {
      c.turns = P.Positive(node, full);
      have_turns = true;
    } else if (key == "period") {
      c.period = P.Positive(node, full);
      have_period = true;
    } else if (key == "ramp") {
      c.ramp = P.Positive(node, full);
      have_ramp = true;
    } else {
      P.Unknown(full, "center, normal, turns, period, ramp");
    }
  }
  if (!have_center) P.Fail("circle.center", "missing");
  if (!have_normal) P.Fail("circle.normal", "missing");
  if (!have_turns) P.Fail("circle.turns", "missing");
  if (!have_period) P.Fail("circle.period", "missing");
  if (!have_ramp) c.ramp = std::min(c.period, c.turns * c.period);
  if (c.ramp > c.turns * c.period) {
    P.Fail("circle.ramp", "expected a value <= turns * period = " +
                              Parser::Format(c.turns * c.period) + " s, got " + Parser::Format(c.ramp));
  }
}

void ParseTargets(const Parser& P, const toml::table& t, Scenario& s) {
  TargetDefaults& d = s.targets;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "targets." + key;
    if (key == "max_speed") d.max_speed = P.Positive(node, full);
    else if (key == "max_acceleration") d.max_acceleration = P.Positive(node, full);
    else if (key == "tolerance") d.tolerance = P.Positive(node, full);
    else if (key == "give_up_after") d.give_up_after = P.NonNegative(node, full);
    else if (key == "max_angular_speed") d.max_angular_speed = P.Positive(node, full);
    else if (key == "max_angular_acceleration") d.max_angular_acceleration = P.Positive(node, full);
    else if (key == "angle_tolerance") d.angle_tolerance = P.Positive(node, full);
    else P.Unknown(full, "max_speed, max_acceleration, tolerance, give_up_after, max_angular_speed, "
                         "max_angular_acceleration, angle_tolerance");
  }
}

void ParseTask(const Parser& P, const toml::table& t, Scenario& s) {
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "task." + key;
    if (key == "type") {
      s.task_type = P.String(node, full);
      if (s.task_type != "position" && s.task_type != "orientation" && s.task_type != "pose")
        P.Fail(full, "expected \"position\", \"orientation\" or \"pose\", got \"" + s.task_type + "\"");
    } else if (key == "frame") {
      s.frame = P.String(node, full);
      if (s.frame.empty()) P.Fail(full, "expected a non-empty frame name");
    } else if (key == "rotation") {
      s.task_rotation = Vector3(P, node, full);
    } else {
      P.Unknown(full, "type, frame, rotation");
    }
  }
}

void ParseBounds(const Parser& P, const toml::table& t, Scenario& s) {
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "bounds." + key;
    if (key == "eta_p") {
      s.eta_p = P.Number(node, full);
      if (!(s.eta_p > 0.0 && s.eta_p <= 1.0)) P.Fail(full, "expected a value in (0, 1], got " + Parser::Format(s.eta_p));
    } else if (key == "mu_p") {
      s.mu_p = P.Number(node, full);
      P.RequirePositive(s.mu_p, full);
    } else if (key == "mu_v") {
      s.mu_v = P.Number(node, full);
      P.RequirePositive(s.mu_v, full);
    } else if (key == "joint_limit_conversion") {
      const std::string v = P.String(node, full);
      if (v == "paper") s.joint_limit_conversion = qp::JointLimitConversion::kPaper;
      else if (v == "cascaded") s.joint_limit_conversion = qp::JointLimitConversion::kCascaded;
      else P.Fail(full, "expected \"paper\" or \"cascaded\", got \"" + v + "\"");
    } else if (key == "torque_rows") {
      s.torque_rows = P.Bool(node, full);
    } else {
      P.Unknown(full, "eta_p, mu_p, mu_v, joint_limit_conversion, torque_rows");
    }
  }
}

void ParseObstacle(const Parser& P, const toml::table& t, Scenario& s) {
  ObstacleSpec& o = s.obstacle;
  o.enabled = true;
  bool have_center = false, have_radius = false, have_points = false;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "obstacle." + key;
    if (key == "center") {
      o.center = Vector3(P, node, full);
      have_center = true;
    } else if (key == "radius") {
      o.radius = P.Number(node, full);
      P.RequirePositive(o.radius, full);
      have_radius = true;
    } else if (key == "margin") {
      o.margin = P.Number(node, full);
      P.RequireNonNegative(o.margin, full);
    } else if (key == "k") {
      o.k = P.Number(node, full);
      P.RequirePositive(o.k, full);
    } else if (key == "k1") {
      o.k1 = P.Number(node, full);
      P.RequirePositive(o.k1, full);
    } else if (key == "k2") {
      o.k2 = P.Number(node, full);
      P.RequirePositive(o.k2, full);
    } else if (key == "points") {
      const toml::array* a = node.as_array();
      if (a == nullptr || a->empty()) P.Fail(full, "expected a non-empty array of frame names");
      o.points.clear();
      for (const auto& e : *a) {
        const auto* v = e.as_string();
        if (v == nullptr || v->get().empty()) P.Fail(full, "expected frame names (strings)");
        o.points.push_back(v->get());
      }
      have_points = true;
    } else {
      P.Unknown(full, "center, radius, margin, points, k, k1, k2");
    }
  }
  if (!have_center) P.Fail("obstacle.center", "missing");
  if (!have_radius) P.Fail("obstacle.radius", "missing");
  if (!have_points) P.Fail("obstacle.points", "missing");
  if (o.k1 * o.k1 < 4.0 * o.k2) {
    P.Fail("obstacle.k1", "expected k1^2 >= 4 k2 (no overshoot into the sphere), got k1 = " +
                              Parser::Format(o.k1) + ", k2 = " + Parser::Format(o.k2));
  }
}

void ParseGains(const Parser& P, const toml::table& t, Scenario& s) {
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "gains." + key;
    double* target = nullptr;
    if (key == "task_kp") target = &s.gains.task_kp;
    else if (key == "task_kd") target = &s.gains.task_kd;
    else if (key == "velocity_task_kp") target = &s.gains.velocity_task_kp;
    else if (key == "joint_kp") target = &s.gains.joint_kp;
    else if (key == "joint_kd") target = &s.gains.joint_kd;
    else if (key == "hold_kd") target = &s.gains.hold_kd;
    else if (key == "self_motion_damping") target = &s.gains.self_motion_damping;
    else P.Unknown(full, "task_kp, task_kd, velocity_task_kp, joint_kp, joint_kd, hold_kd, self_motion_damping");
    *target = P.Number(node, full);
    P.RequireNonNegative(*target, full);
  }
}

void ParseLimits(const Parser& P, const toml::table& t, Scenario& s) {
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "limits." + key;
    LimitValue* target = nullptr;
    bool scale = false;
    if (key == "q_min") target = &s.limits.q_min;
    else if (key == "q_max") target = &s.limits.q_max;
    else if (key == "qd_max") target = &s.limits.qd_max;
    else if (key == "qdd_max") target = &s.limits.qdd_max;
    else if (key == "tau_max") target = &s.limits.tau_max;
    else if (key == "q_scale") { target = &s.limits.q_scale; scale = true; }
    else if (key == "qd_scale") { target = &s.limits.qd_scale; scale = true; }
    else if (key == "qdd_scale") { target = &s.limits.qdd_scale; scale = true; }
    else if (key == "tau_scale") { target = &s.limits.tau_scale; scale = true; }
    else {
      P.Unknown(full, "q_min, q_max, qd_max, qdd_max, tau_max, q_scale, "
                   "qd_scale, qdd_scale, tau_scale");
    }
    target->values = P.NumberOrNumbers(node, full);
    if (scale || key == "qd_max" || key == "qdd_max" || key == "tau_max") {
      for (double v : target->values) P.RequirePositive(v, full);
    }
  }
}

void ParseSolver(const Parser& P, const toml::table& t, Scenario& s) {
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string full = "solver." + key;
    if (key == "tolerance") {
      s.solver.tolerance = P.Number(node, full);
      P.RequirePositive(s.solver.tolerance, full);
    } else if (key == "inaccurate_tolerance") {
      s.solver.inaccurate_tolerance = P.Number(node, full);
      P.RequirePositive(s.solver.inaccurate_tolerance, full);
    } else if (key == "max_iterations") {
      s.solver.max_iterations = static_cast<int>(P.Integer(node, full, 0, 1000000000));
      if (s.solver.max_iterations < 1) P.Fail(full, "expected an integer >= 1, got 0");
    } else if (key == "time_cap_us") {
      s.solver.time_cap_us = P.Number(node, full);
      P.RequireNonNegative(s.solver.time_cap_us, full);
    } else if (key == "warm_start") {
      s.solver.warm_start = P.Bool(node, full);
    } else if (key == "method") {
      const std::string m = P.String(node, full);
      const char* error = nullptr;
      if (!qp::ParseMethod(m.c_str(), &s.solver.method, &error))
        P.Fail(full, std::string(error) + ", got \"" + m + "\"");
    } else if (key == "gamma") {
      s.solver.gamma = P.Number(node, full);
      P.RequirePositive(s.solver.gamma, full);
    } else if (key == "network_settle_time") {
      s.solver.network_settle_time_s = P.Number(node, full);
      P.RequireNonNegative(s.solver.network_settle_time_s, full);
    } else if (key == "network_scaling") {
      s.solver.network_scaling = P.Bool(node, full);
    } else if (key == "network_substeps") {
      s.solver.network_substeps = static_cast<int>(P.Integer(node, full, 0, 1000000000));
      if (s.solver.network_substeps < 1) P.Fail(full, "expected an integer >= 1, got 0");
    } else {
      P.Unknown(full, "tolerance, inaccurate_tolerance, max_iterations, time_cap_us, warm_start, "
                      "method, gamma, network_substeps, network_settle_time, network_scaling");
    }
  }
}

// Exactly one reference table, and its keys consistent with [task] and the duration.
void CheckPathTables(const Parser& P, const std::vector<std::string>& paths, bool have_rotation,
                     const Scenario& s) {
  if (paths.empty()) {
    P.Fail("line", "missing: expected one of [line], [waypoints], [circle], [targets]");
  }
  if (paths.size() > 1) {
    P.Fail(paths[1], "expected one of [line], [waypoints], [circle], [targets], got both [" + paths[0] +
                         "] and [" + paths[1] + "]");
  }
  if (s.path != Scenario::Path::kLine && have_rotation) {
    P.Fail("task.rotation", "only with [line] (the waypoints give their own rotations)");
  }
  const bool oriented = s.task_type != "position";
  if (s.path == Scenario::Path::kWaypoints) {
    if (oriented && s.waypoints.rotations.empty()) {
      P.Fail("waypoints.rotations", "missing (required for an orientation or pose task)");
    }
    if (!oriented && !s.waypoints.rotations.empty()) {
      P.Fail("waypoints.rotations", "not allowed for a position task");
    }
    if (s.waypoints.times.back() > s.duration) {
      P.Fail("waypoints.times", "the last time " + Parser::Format(s.waypoints.times.back()) +
                                    " s is after duration = " + Parser::Format(s.duration) + " s");
    }
  }
  if (s.path == Scenario::Path::kCircle) {
    const double end = s.circle.turns * s.circle.period + s.circle.ramp;
    if (end > s.duration) {
      P.Fail("circle", "turns * period + ramp = " + Parser::Format(end) +
                           " s is longer than duration = " + Parser::Format(s.duration) + " s");
    }
  }
}

}  // namespace

bool IsKnownScheme(const std::string& name) {
  for (const char* s : kSchemeNames) {
    if (name == s) return true;
  }
  return false;
}

std::string UnknownSchemeMessage(const std::string& name) {
  return "unknown scheme \"" + name + "\" (expected " + SchemeNameList() + ")";
}

Scenario ParseScenario(const std::string& toml_text, const std::string& base_dir,
                       const std::string& label) {
  const Parser P("scenario", label, ThrowScenarioError);
  const toml::table root = P.Parse(toml_text);

  Scenario s;
  s.urdf = paths::DefaultUrdf();
  bool have_name = false, have_q0 = false, have_duration = false, have_rotation = false;
  std::vector<std::string> paths;  // the reference tables given
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key == "name") {
      s.name = P.String(node, key);
      if (s.name.empty()) P.Fail(key, "expected a non-empty string");
      have_name = true;
    } else if (key == "urdf") {
      const std::string u = P.String(node, key);
      if (u.empty()) P.Fail(key, "expected a non-empty path");
      s.urdf = ResolveUrdf(u, base_dir);
    } else if (key == "frame") {
      s.frame = P.String(node, key);
      if (s.frame.empty()) P.Fail(key, "expected a non-empty frame name");
    } else if (key == "q0") {
      const auto v = P.Numbers(node, key);
      if (v.empty()) P.Fail(key, "expected at least one joint position (rad)");
      s.q0 = v;
      have_q0 = true;
    } else if (key == "duration") {
      s.duration = P.Number(node, key);
      P.RequirePositive(s.duration, key);
      have_duration = true;
    } else if (key == "hold") {
      s.hold = P.Number(node, key);
      P.RequireNonNegative(s.hold, key);
    } else if (key == "rate_hz") {
      s.rate_hz = P.Number(node, key);
      if (!(s.rate_hz >= 1.0 && s.rate_hz <= 10000.0)) {
        P.Fail(key, "expected a rate in [1, 10000] Hz, got " + Parser::Format(s.rate_hz));
      }
    } else if (key == "scheme") {
      s.scheme = P.String(node, key);
      if (!IsKnownScheme(s.scheme)) {
        P.Fail(key, UnknownSchemeMessage(s.scheme));
      }
    } else if (key == "line") {
      ParseLine(P, P.Table(node, key), s);
      s.path = Scenario::Path::kLine;
      paths.push_back(key);
    } else if (key == "waypoints") {
      ParseWaypoints(P, P.Table(node, key), s);
      s.path = Scenario::Path::kWaypoints;
      paths.push_back(key);
    } else if (key == "circle") {
      ParseCircle(P, P.Table(node, key), s);
      s.path = Scenario::Path::kCircle;
      paths.push_back(key);
    } else if (key == "targets") {
      ParseTargets(P, P.Table(node, key), s);
      s.path = Scenario::Path::kTargets;
      paths.push_back(key);
    } else if (key == "task") {
      ParseTask(P, P.Table(node, key), s);
      have_rotation = P.Table(node, key).contains("rotation");
    } else if (key == "bounds") {
      ParseBounds(P, P.Table(node, key), s);
    } else if (key == "obstacle") {
      ParseObstacle(P, P.Table(node, key), s);
    } else if (key == "gains") {
      ParseGains(P, P.Table(node, key), s);
    } else if (key == "limits") {
      ParseLimits(P, P.Table(node, key), s);
    } else if (key == "solver") {
      ParseSolver(P, P.Table(node, key), s);
    } else {
      P.Unknown(key, "name, urdf, frame, q0, duration, hold, rate_hz, scheme, "
                  "line, waypoints, circle, targets, task, bounds, obstacle, gains, limits, solver");
    }
  }
  if (!have_name) P.Fail("name", "missing");
  if (!have_q0) P.Fail("q0", "missing");
  if (!have_duration) P.Fail("duration", "missing");
  CheckPathTables(P, paths, have_rotation, s);
  return s;
}

Scenario LoadScenarioFile(const std::string& name_or_path) {
  const std::string path = paths::ResolveScenario(name_or_path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError("scenario " + path + ": cannot open file");
  std::ostringstream os;
  os << in.rdbuf();
  const fs::path p(path);
  const std::string base = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  Scenario s = ParseScenario(os.str(), base, p.filename().string());
  s.source_path = path;
  return s;
}

namespace {

void Expand(const LimitValue& v, int n, const char* key, Eigen::VectorXd& out) {
  if (!v.present()) return;
  if (v.values.size() == 1) {
    out.setConstant(n, v.values[0]);
  } else if (static_cast<int>(v.values.size()) == n) {
    for (int i = 0; i < n; ++i) out[i] = v.values[static_cast<size_t>(i)];
  } else {
    throw ScenarioError(std::string("scenario limits.") + key + ": expected 1 or " +
                        std::to_string(n) + " values, got " + std::to_string(v.values.size()));
  }
}

}  // namespace

void ApplyLimits(const LimitOverrides& limits, model::Model& model) {
  const int n = model.nq;
  Expand(limits.q_min, n, "q_min", model.q_min);
  Expand(limits.q_max, n, "q_max", model.q_max);
  Expand(limits.qd_max, n, "qd_max", model.qd_max);
  Expand(limits.qdd_max, n, "qdd_max", model.qdd_max);
  Expand(limits.tau_max, n, "tau_max", model.tau_max);

  Eigen::VectorXd f;
  if (limits.q_scale.present()) {
    f.setOnes(n);
    Expand(limits.q_scale, n, "q_scale", f);
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(model.q_min[i]) || !std::isfinite(model.q_max[i])) continue;
      const double mid = 0.5 * (model.q_min[i] + model.q_max[i]);
      const double half = 0.5 * (model.q_max[i] - model.q_min[i]) * f[i];
      model.q_min[i] = mid - half;
      model.q_max[i] = mid + half;
    }
  }
  const std::pair<const LimitValue*, Eigen::VectorXd*> scales[] = {
      {&limits.qd_scale, &model.qd_max},
      {&limits.qdd_scale, &model.qdd_max},
      {&limits.tau_scale, &model.tau_max}};
  const char* names[] = {"qd_scale", "qdd_scale", "tau_scale"};
  for (int k = 0; k < 3; ++k) {
    if (!scales[k].first->present()) continue;
    f.setOnes(n);
    Expand(*scales[k].first, n, names[k], f);
    scales[k].second->array() *= f.array();
  }

  for (int i = 0; i < n; ++i) {
    const std::string j = std::to_string(i);
    if (!(model.q_min[i] < model.q_max[i])) {
      throw ScenarioError("scenario limits: joint " + j + ": expected q_min < q_max, got " +
                          Parser::Format(model.q_min[i]) + " >= " + Parser::Format(model.q_max[i]));
    }
    if (!(model.qd_max[i] > 0.0)) throw ScenarioError("scenario limits: joint " + j + ": qd_max must be > 0");
    if (!(model.qdd_max[i] > 0.0)) throw ScenarioError("scenario limits: joint " + j + ": qdd_max must be > 0");
    if (!(model.tau_max[i] > 0.0)) throw ScenarioError("scenario limits: joint " + j + ": tau_max must be > 0");
  }
}

model::Model LoadScenarioModel(const Scenario& scenario) {
  model::Model m;
  try {
    m = model::LoadUrdfFile(scenario.urdf);
  } catch (const std::exception& e) {
    throw ScenarioError("scenario " + scenario.name + ": urdf '" + scenario.urdf + "': " + e.what());
  }
  ApplyLimits(scenario.limits, m);
  return m;
}

Eigen::Vector3d LineStart(const model::Model& model, const Scenario& s) {
  if (!s.line_start_fk) return s.line_start;
  if (static_cast<int>(s.q0.size()) != model.nq) {
    std::ostringstream os;
    os << "scenario " << s.name << ": q0: expected " << model.nq << " joint positions, got " << s.q0.size();
    throw ScenarioError(os.str());
  }
  model::Data data(model);
  model::ComputeKinematics(model, data, model.FrameId(s.frame),
                           Eigen::Map<const Eigen::VectorXd>(s.q0.data(), model.nq));
  return data.p;
}

}  // namespace lvi::control
