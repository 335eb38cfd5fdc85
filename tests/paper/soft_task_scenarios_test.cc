// Hard limits, soft task (issue 12, item 1) in closed loop with the Bullet plant in process
// (lvi_sim_core, direct transport, no clock in the loop), every QP scheme on
//   scenarios/reach.toml     a line from the paper's start that ends 7 cm beyond the arm's reach,
//                            through the elbow's stretch singularity;
//   scenarios/singular.toml  a reachable line that passes 2.5 cm from the shoulder singularity.
// Judged here, from the per-tick CSV and the URDF's own limits (loaded in the test):
//   * no position, velocity, acceleration (finite difference of the plant's qd over plant time,
//     computed here) or torque limit broken on any tick, every number finite, no fallback;
//   * reach: the final distance to the target within 2 cm of the smallest distance the arm can
//     reach inside its joint limits, found here by a dense grid over joints 1-3 refined by a
//     pattern search (the wrist centre does not depend on joints 4-6, checked here too);
//   * reach: at rest at the end (|qd| <= 0.05 rad/s over the last 0.5 s of the hold), not
//     cycling through the stretch singularity (what an undamped least squares did);
//   * singular: the (reachable) end point reached within 1 mm;
//   * both scenarios really exercise the relaxation (task_relaxed ticks > 0).
#include <unistd.h>

#include "qp/qp_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "controller/control/task.h"
#include "model/arm_model.h"
#include "sim/sim_runner.h"

namespace lvi::tools {
namespace {

namespace fs = std::filesystem;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int Col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
};

// Numeric CSV; a field that is not a number (the status name) becomes NaN.
Table ReadTable(const std::string& path) {
  Table t;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return t;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) t.header.push_back(f);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) {
      char* end = nullptr;
      const double v = std::strtod(f.c_str(), &end);
      row.push_back(end != f.c_str() && *end == '\0' ? v : std::numeric_limits<double>::quiet_NaN());
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

struct Check {
  int rows = 0, position = 0, velocity = 0, acceleration = 0, torque = 0, nonfinite = 0;
  double max_acc_ratio = 0.0;  // max |qdd| / qdd_max
  double tail_max_qd = 0.0;    // max |qd| over the last 0.5 s, rad/s
  std::vector<double> q_last;
  int total() const { return position + velocity + acceleration + torque + nonfinite; }
};

// dt: the plant's step (1 / rate). The CSV prints 9 significant digits, so each qd carries up to
// 5e-9 |qd| of rounding; the finite difference gets that slack (<= 2e-5 rad/s^2 at 2 rad/s), on
// top of the 1e-9 the logger allows.
Check AgainstUrdfLimits(const Table& t, const model::Model& m, double dt) {
  Check c;
  const int n = m.nq;
  const int ct = t.Col("t_s");  // checked finite; dt comes from the rate
  std::vector<int> cq, cqd, ctau;
  for (int i = 0; i < n; ++i) {
    cq.push_back(t.Col("q" + std::to_string(i) + "_rad"));
    cqd.push_back(t.Col("qd" + std::to_string(i) + "_rad_s"));
    ctau.push_back(t.Col("tau_cmd" + std::to_string(i) + "_nm"));
  }
  EXPECT_GE(ct, 0);
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(cq[i], 0);
    EXPECT_GE(cqd[i], 0);
    EXPECT_GE(ctau[i], 0);
  }
  const double tol = 1e-9;
  const std::vector<double>* prev = nullptr;
  for (const auto& r : t.rows) {
    ++c.rows;
    bool p = false, v = false, a = false, tq = false, nf = !std::isfinite(r[ct]);
    for (int i = 0; i < n; ++i) {
      const double q = r[cq[i]], qd = r[cqd[i]], tau = r[ctau[i]];
      nf |= !std::isfinite(q) || !std::isfinite(qd) || !std::isfinite(tau);
      p |= q < m.q_min[i] - tol || q > m.q_max[i] + tol;
      v |= std::fabs(qd) > m.qd_max[i] + tol;
      tq |= std::fabs(tau) > m.tau_max[i] + tol;
      if (prev != nullptr) {
        const double qd_prev = (*prev)[cqd[i]];
        const double qdd = (qd - qd_prev) / dt;
        const double print_slack = 5e-9 * (std::fabs(qd) + std::fabs(qd_prev)) / dt;
        a |= std::fabs(qdd) > m.qdd_max[i] + tol + print_slack;
        c.max_acc_ratio = std::max(c.max_acc_ratio, std::fabs(qdd) / m.qdd_max[i]);
      }
    }
    c.position += p;
    c.velocity += v;
    c.acceleration += a;
    c.torque += tq;
    c.nonfinite += nf;
    prev = &r;
  }
  if (!t.rows.empty()) {
    for (int i = 0; i < n; ++i) c.q_last.push_back(t.rows.back()[cq[i]]);
    const double t_end = t.rows.back()[ct];
    for (auto it = t.rows.rbegin(); it != t.rows.rend() && (*it)[ct] >= t_end - 0.5; ++it)
      for (int i = 0; i < n; ++i) c.tail_max_qd = std::max(c.tail_max_qd, std::fabs((*it)[cqd[i]]));
  }
  return c;
}

// The smallest distance from `target` the frame reaches with joints 1-3 inside the URDF limits
// (joints 4-6 at 0; they do not move the wrist centre). Grid of 41^3, then a pattern search
// (steps halved down to 1e-8 rad) from the 8 best grid points.
double MinReachableDistance(const model::Model& m, int frame, const Eigen::Vector3d& target) {
  model::Data d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.nq);
  auto dist = [&](const Eigen::Vector3d& q3) {
    q.head<3>() = q3;
    return (model::FramePose(m, d, frame, q).translation() - target).norm();
  };
  const int g = 41;
  std::vector<std::pair<double, Eigen::Vector3d>> grid;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        Eigen::Vector3d q3;
        const int idx[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) q3[a] = m.q_min[a] + (m.q_max[a] - m.q_min[a]) * idx[a] / (g - 1);
        grid.emplace_back(dist(q3), q3);
      }
  std::partial_sort(grid.begin(), grid.begin() + 8, grid.end(),
                    [](const auto& x, const auto& y) { return x.first < y.first; });
  double best = std::numeric_limits<double>::infinity();
  for (int s = 0; s < 8; ++s) {
    Eigen::Vector3d x = grid[static_cast<size_t>(s)].second;
    double fx = grid[static_cast<size_t>(s)].first;
    double h = (m.q_max[0] - m.q_min[0]) / (g - 1);
    while (h > 1e-8) {
      bool improved = false;
      for (int a = 0; a < 3; ++a)
        for (double sign : {-1.0, 1.0}) {
          Eigen::Vector3d y = x;
          y[a] = std::clamp(y[a] + sign * h, m.q_min[a], m.q_max[a]);
          const double fy = dist(y);
          if (fy < fx) {
            x = y;
            fx = fy;
            improved = true;
          }
        }
      if (!improved) h *= 0.5;
    }
    best = std::min(best, fx);
  }
  return best;
}

struct SimRun {
  Check check;
  nlohmann::json summary;
  int64_t fallbacks = 0;
  Eigen::Vector3d p_last = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
};

SimRun RunScenario(const std::string& name, const std::string& scheme, const model::Model& urdf,
                   qp::Method method = qp::Method::kActiveSet) {
  control::Scenario sc = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/" + name + ".toml");
  sc.scheme = scheme;
  sc.solver.method = method;
  const fs::path dir = fs::temp_directory_path() /
                       ("lvi_softtask_" + name + "_" + scheme + "_" + qp::ToString(method) + "_" +
                        std::to_string(::getpid()));
  fs::create_directories(dir);
  SimSettings s;
  s.measure_timing = false;
  s.csv_path = (dir / "ticks.csv").string();
  const SimResult r = RunSim(sc, s);
  const Table t = ReadTable(s.csv_path);
  fs::remove_all(dir);
  SimRun run;
  run.summary = r.summary;
  run.fallbacks = r.fallbacks;
  run.check = AgainstUrdfLimits(t, urdf, 1.0 / sc.rate_hz);
  EXPECT_EQ(run.check.rows, r.ticks);
  const int frame = urdf.FrameId(sc.frame);
  model::Data d(urdf);
  const Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), urdf.nq);
  const Eigen::Vector3d start =
      sc.line_start_fk ? Eigen::Vector3d(model::FramePose(urdf, d, frame, q0).translation())
                       : sc.line_start;
  run.target = start + sc.line_delta;
  if (static_cast<int>(run.check.q_last.size()) == urdf.nq) {
    const Eigen::VectorXd ql = Eigen::Map<const Eigen::VectorXd>(run.check.q_last.data(), urdf.nq);
    run.p_last = model::FramePose(urdf, d, frame, ql).translation();
  }
  return run;
}

int64_t Count(const nlohmann::json& summary, const char* status) {
  const auto& c = summary.at("solver_status_counts");
  return c.contains(status) ? c.at(status).get<int64_t>() : 0;
}

void ExpectWithinLimits(const SimRun& r, const std::string& what) {
  const Check& c = r.check;
  EXPECT_EQ(c.position, 0) << what;
  EXPECT_EQ(c.velocity, 0) << what;
  EXPECT_EQ(c.acceleration, 0) << what;
  EXPECT_EQ(c.torque, 0) << what;
  EXPECT_EQ(c.nonfinite, 0) << what;
  EXPECT_EQ(r.fallbacks, 0) << what;
  EXPECT_EQ(Count(r.summary, "infeasible"), 0) << what;  // every infeasible tick relaxed
  EXPECT_GT(Count(r.summary, "task_relaxed"), 0) << what;
  // The logger core's own counts (exact doubles, URDF limits, 1e-9 slack) agree.
  for (const char* kind : {"position", "velocity", "acceleration", "torque"})
    EXPECT_EQ(r.summary["limit_violations"][kind].get<int64_t>(), 0) << what << " " << kind;
}

class SoftTaskScenario : public ::testing::TestWithParam<const char*> {
 protected:
  static void SetUpTestSuite() {
    urdf_ = new model::Model(model::LoadUrdfFile(LVI_SOURCE_DIR "/models/puma560/puma560.urdf"));
  }
  static void TearDownTestSuite() {
    delete urdf_;
    urdf_ = nullptr;
  }
  static model::Model* urdf_;
};
model::Model* SoftTaskScenario::urdf_ = nullptr;

// The search's premise: the wrist centre moves with joints 1-3 only.
TEST(SoftTaskReach, WristCentreDoesNotDependOnTheWristJoints) {
  const model::Model m = model::LoadUrdfFile(LVI_SOURCE_DIR "/models/puma560/puma560.urdf");
  model::Data d(m);
  const int f = m.FrameId("wrist_center");
  Eigen::VectorXd q(m.nq);
  q << 0.3, 0.7, -1.9, 0.0, 0.0, 0.0;
  const Eigen::Vector3d p0 = model::FramePose(m, d, f, q).translation();
  q.tail<3>() << 1.1, -0.8, 2.0;
  EXPECT_LT((model::FramePose(m, d, f, q).translation() - p0).norm(), 1e-12);
}

void ExpectReachAsCloseAsItCan(const SimRun& r, const model::Model& urdf, const char* what) {
  ExpectWithinLimits(r, std::string("reach/") + what);
  const double d_min = MinReachableDistance(urdf, urdf.FrameId("wrist_center"), r.target);
  const double d_final = (r.p_last - r.target).norm();
  std::printf("[ reach ] %s: final distance %.5f m, reachable minimum %.5f m (+%.2f mm), "
              "relaxed %lld ticks, max |qdd|/qdd_max %.6f, max |qd| last 0.5 s %.4f\n",
              what, d_final, d_min, 1e3 * (d_final - d_min),
              static_cast<long long>(Count(r.summary, "task_relaxed")), r.check.max_acc_ratio,
              r.check.tail_max_qd);
  EXPECT_GT(d_min, 0.05);  // the target is out of reach (else the test proves nothing)
  EXPECT_GE(d_final, d_min - 1e-9);
  EXPECT_LE(d_final, d_min + 0.02);
  EXPECT_LE(r.check.tail_max_qd, 0.05);
}

// The paper's inversion-free method (qp_solver.h, "projection") on the same scenarios: it cannot
// certify infeasibility, so its capped ticks go to the relaxation (soft_task.h); the limits and
// the reach bound are the same.
class ProjectionSoftTaskScenario : public SoftTaskScenario {};

TEST_P(ProjectionSoftTaskScenario, ReachEndsAsCloseAsTheArmCanGet) {
  const SimRun r = RunScenario("reach", GetParam(), *urdf_, qp::Method::kProjection);
  ExpectReachAsCloseAsItCan(r, *urdf_, (std::string("projection/") + GetParam()).c_str());
}

TEST_P(ProjectionSoftTaskScenario, SingularPathIsFollowedWithinTheLimits) {
  const SimRun r = RunScenario("singular", GetParam(), *urdf_, qp::Method::kProjection);
  ExpectWithinLimits(r, std::string("projection/singular/") + GetParam());
  EXPECT_LE((r.p_last - r.target).norm(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, ProjectionSoftTaskScenario,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

TEST_P(SoftTaskScenario, ReachEndsAsCloseAsTheArmCanGet) {
  const SimRun r = RunScenario("reach", GetParam(), *urdf_);
  ExpectWithinLimits(r, std::string("reach/") + GetParam());
  const double d_min = MinReachableDistance(*urdf_, urdf_->FrameId("wrist_center"), r.target);
  const double d_final = (r.p_last - r.target).norm();
  std::printf("[ reach ] %s: final distance %.5f m, reachable minimum %.5f m (+%.2f mm), "
              "relaxed %lld ticks, max |qdd|/qdd_max %.6f, max |qd| last 0.5 s %.4f\n",
              GetParam(), d_final, d_min, 1e3 * (d_final - d_min),
              static_cast<long long>(Count(r.summary, "task_relaxed")), r.check.max_acc_ratio,
              r.check.tail_max_qd);
  EXPECT_GT(d_min, 0.05);  // the target is out of reach (else the test proves nothing)
  EXPECT_GE(d_final, d_min - 1e-9);
  EXPECT_LE(d_final, d_min + 0.02);
  EXPECT_LE(r.check.tail_max_qd, 0.05);
}

TEST_P(SoftTaskScenario, SingularPathIsFollowedWithinTheLimits) {
  const SimRun r = RunScenario("singular", GetParam(), *urdf_);
  ExpectWithinLimits(r, std::string("singular/") + GetParam());
  const double d_final = (r.p_last - r.target).norm();
  std::printf("[ singular ] %s: final distance %.3e m, error max %.3e m, relaxed %lld ticks, "
              "max |qdd|/qdd_max %.6f\n",
              GetParam(), d_final, r.summary["ee_error_max_m"].get<double>(),
              static_cast<long long>(Count(r.summary, "task_relaxed")), r.check.max_acc_ratio);
  EXPECT_LE(d_final, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, SoftTaskScenario,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

}  // namespace
}  // namespace lvi::tools
