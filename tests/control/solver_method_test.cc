// The solver method per scenario ([solver] method): parsing, the settings the controller
// gives the solver, and the closed loop with the Bullet plant (tools/lvi_sim's core, direct
// transport) for method = "projection" (every QP scheme on paper and tool) and "network".
// Limits and the end-effector error are checked here, per tick, against the URDF's limits and
// the project model's forward kinematics, not taken from the run's own summary.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/control/task.h"
#include "model/arm_model.h"
#include "tests/control/closed_loop.h"
#include "sim/sim_runner.h"

namespace lvi::control {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The scenario file with a [solver] section appended (paper.toml and tool.toml have none).
Scenario WithSolver(const std::string& name, const std::string& solver_toml) {
  const std::string dir = std::string(LVI_SOURCE_DIR) + "/scenarios";
  const std::string text = ReadText(dir + "/" + name + ".toml") + "\n[solver]\n" + solver_toml;
  return ParseScenario(text, dir, name + ".toml+solver");
}

TEST(SolverMethodTest, ScenarioSelectsTheMethod) {
  EXPECT_EQ(WithSolver("paper", "method = \"projection\"\n").solver.method, qp::Method::kProjection);
  EXPECT_EQ(WithSolver("paper", "method = \"network\"\n").solver.method, qp::Method::kNetwork);
  EXPECT_EQ(WithSolver("paper", "method = \"active_set\"\n").solver.method, qp::Method::kActiveSet);
  // The old name is refused, with one line that names the new one.
  try {
    WithSolver("paper", "method = \"discrete\"\n");
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("active_set"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_EQ(LoadScenarioFile(std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml").solver.method,
            qp::Method::kActiveSet);  // the default
  try {
    WithSolver("paper", "method = \"pc\"\n");
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("solver.method"), std::string::npos) << msg;
    EXPECT_NE(msg.find("projection"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  const Scenario s = WithSolver("paper", "network_settle_time = 0.5\nnetwork_scaling = true\n");
  EXPECT_EQ(s.solver.network_settle_time_s, 0.5);
  EXPECT_TRUE(s.solver.network_scaling);
  EXPECT_THROW(WithSolver("paper", "network_settle_time = -1.0\n"), ScenarioError);
}

TEST(SolverMethodTest, NetworkStepFollowsTheRate) {
  for (double rate : {250.0, 1000.0, 4000.0}) {
    Scenario s = WithSolver("paper", "method = \"network\"\n");
    s.rate_hz = rate;
    Controller ctl(s);
    EXPECT_DOUBLE_EQ(ctl.solver_settings().network_dt_s, 1.0 / rate);
  }
}

// A fallback tick does not reset the network: the next tick's x continues from the network's
// state instead of restarting from u = 0.
TEST(SolverMethodTest, NetworkStateSurvivesAFallbackTick) {
  Scenario s = WithSolver("paper", "method = \"network\"\ninaccurate_tolerance = 1e-3\n");
  s.scheme = "mvn";
  Controller ctl(s);
  const model::Model& m = ctl.model();
  testing::ExactPlant plant(m);
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), m.nq);
  st.qd = Eigen::VectorXd::Zero(m.nq);
  const double dt = 1.0 / s.rate_hz;
  Eigen::VectorXd x_before;
  for (int k = 0; k <= 2002; ++k) {
    if (k == 2001) ctl.InjectSolverFailureForTest(1);
    st.seq = k;
    const Command& c = ctl.Step(st, k * dt);
    if (k == 2000) x_before = c.status.x;
    if (k == 2001) {
      EXPECT_TRUE(c.status.fallback);
    }
    if (k == 2002) {
      EXPECT_FALSE(c.status.fallback);
      EXPECT_NE(c.status.solver_status, qp::Status::kMaxIterations);
      ASSERT_GT(x_before.norm(), 0.05);  // t = 2 s: the arm moves (rad/s)
      EXPECT_LE((c.status.x - x_before).norm(), 0.05 * x_before.norm());
    }
    plant.Step(st.q, st.qd, c.tau, dt);
  }
}

struct LoopCheck {
  bool completed = false;
  int ticks = 0;
  double ee_max = 0.0;
  int position = 0, velocity = 0, acceleration = 0, torque = 0;
  int fallbacks = 0;
  std::map<std::string, int> statuses;
  std::string first_violation;
};

// One closed-loop run with the Bullet plant; every tick of its CSV checked against the URDF.
LoopCheck RunAndCheck(const Scenario& scenario) {
  const std::string dir = (fs::temp_directory_path() /
                           ("lvi_solver_method_" + scenario.name + "_" + scenario.scheme + "_" +
                            std::to_string(::getpid())))
                              .string();
  fs::create_directories(dir);
  tools::SimSettings ss;
  ss.measure_timing = false;
  ss.csv_path = dir + "/ticks.csv";
  const tools::SimResult r = tools::RunSim(scenario, ss);
  LoopCheck out;
  out.completed = r.completed;
  const model::Model urdf = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  model::Data data(urdf);
  const int n = urdf.nq;
  const int frame = urdf.FrameId(scenario.frame);
  const LineTask task(LineStart(urdf, scenario), scenario.line_delta, scenario.duration);
  std::ifstream in(ss.csv_path);
  std::string line;
  std::getline(in, line);
  std::map<std::string, int> col;
  {
    std::istringstream hs(line);
    std::string name;
    for (int i = 0; std::getline(hs, name, ','); ++i) col[name] = i;
  }
  auto idx = [&](const std::string& name) {
    EXPECT_TRUE(col.count(name)) << "CSV has no column " << name;
    return col.count(name) ? col[name] : 0;
  };
  const int c_t = idx("t_s"), c_status = idx("solver_status"), c_fb = idx("fallback");
  std::vector<int> c_q(n), c_qd(n), c_tau(n);
  for (int j = 0; j < n; ++j) {
    c_q[j] = idx("q" + std::to_string(j) + "_rad");
    c_qd[j] = idx("qd" + std::to_string(j) + "_rad_s");
    c_tau[j] = idx("tau_cmd" + std::to_string(j) + "_nm");
  }
  Eigen::VectorXd q(n), qd(n), qd_prev(n), zero = Eigen::VectorXd::Zero(n);
  double t_prev = -1.0;
  const double tol = 1e-9;
  auto note = [&](const std::string& what, double t) {
    if (out.first_violation.empty()) out.first_violation = what + " at t = " + std::to_string(t);
  };
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
    if (f.size() < col.size()) continue;
    ++out.ticks;
    const double t = std::stod(f[c_t]);
    ++out.statuses[f[c_status]];
    out.fallbacks += std::stoi(f[c_fb]) == 1;
    bool pv = false, vv = false, av = false, tv = false;
    for (int j = 0; j < n; ++j) {
      q[j] = std::stod(f[c_q[j]]);
      qd[j] = std::stod(f[c_qd[j]]);
      const double tau = std::stod(f[c_tau[j]]);
      pv |= q[j] < urdf.q_min[j] - tol || q[j] > urdf.q_max[j] + tol;
      vv |= std::abs(qd[j]) > urdf.qd_max[j] + tol;
      tv |= std::abs(tau) > urdf.tau_max[j] + tol;
      if (t_prev >= 0.0 && t > t_prev)
        av |= std::abs((qd[j] - qd_prev[j]) / (t - t_prev)) > urdf.qdd_max[j] + tol;
    }
    if (pv) note("position", t);
    if (vv) note("velocity", t);
    if (av) note("acceleration", t);
    if (tv) note("torque", t);
    out.position += pv;
    out.velocity += vv;
    out.acceleration += av;
    out.torque += tv;
    model::ComputeAll(urdf, data, frame, q, zero);
    out.ee_max = std::max(out.ee_max, (task.At(t).r - data.p).norm());
    qd_prev = qd;
    t_prev = t;
  }
  fs::remove_all(dir);
  return out;
}

struct Run {
  const char* scenario;
  const char* scheme;
};
// gtest (and ctest's test names) print the parameter with this, not as raw bytes.
void PrintTo(const Run& r, std::ostream* os) { *os << r.scenario << "/" << r.scheme; }
std::string RunName(const ::testing::TestParamInfo<Run>& info) {
  return std::string(info.param.scenario) + "_" + info.param.scheme;
}

class ProjectionClosedLoop : public ::testing::TestWithParam<Run> {};

// The paper's inversion-free method drives the arm: every QP scheme, paper and tool, 1 kHz,
// the whole task plus the hold: |e| <= 1e-4 m, no URDF limit violated, every tick solved.
TEST_P(ProjectionClosedLoop, EeErrorBelow1e4AndNoLimitViolation) {
  Scenario s = WithSolver(GetParam().scenario, "method = \"projection\"\n");
  s.scheme = GetParam().scheme;
  ASSERT_EQ(s.rate_hz, 1000.0);
  const LoopCheck c = RunAndCheck(s);
  EXPECT_TRUE(c.completed);
  EXPECT_EQ(c.ticks, 10500);
  EXPECT_LE(c.ee_max, 1e-4);
  EXPECT_EQ(c.position + c.velocity + c.acceleration + c.torque, 0) << c.first_violation;
  EXPECT_EQ(c.fallbacks, 0);
  EXPECT_EQ(c.statuses.count("solved") ? c.statuses.at("solved") : 0, c.ticks);
}

INSTANTIATE_TEST_SUITE_P(Schemes, ProjectionClosedLoop,
                         ::testing::Values(Run{"paper", "mtn"}, Run{"paper", "iwt"},
                                           Run{"paper", "man"}, Run{"paper", "mke"},
                                           Run{"paper", "mvn"}, Run{"tool", "mtn"},
                                           Run{"tool", "iwt"}, Run{"tool", "man"},
                                           Run{"tool", "mke"}, Run{"tool", "mvn"}),
                         RunName);

// The checker above can fail: on paper_exact.toml (eq. 14 as written) MTN's wrist joint 5 runs
// into its -100 deg stop (docs/SOLVER.md), which it must flag as position violations.
TEST(SolverMethodTest, CheckerFlagsTheKnownViolationOfPaperExactMtn) {
  Scenario s = WithSolver("paper_exact", "method = \"projection\"\n");
  s.scheme = "mtn";
  const LoopCheck c = RunAndCheck(s);
  EXPECT_GT(c.position, 0) << "ee_max " << c.ee_max;
}

class NetworkClosedLoop : public ::testing::TestWithParam<Run> {};

// The paper's network against the moving QP at the default gamma = 1e4, accepted as usable
// up to residual 1e-3 (inaccurate_tolerance): MAN, MKE and MVN drive the arm on paper.
// (MTN and IWT do not at this gamma: docs/RESULTS.md.)
TEST_P(NetworkClosedLoop, EeErrorBelow1e4AndNoLimitViolation) {
  Scenario s = WithSolver(GetParam().scenario, "method = \"network\"\ninaccurate_tolerance = 1e-3\n");
  s.scheme = GetParam().scheme;
  const LoopCheck c = RunAndCheck(s);
  EXPECT_TRUE(c.completed);
  EXPECT_LE(c.ee_max, 1e-4);
  EXPECT_EQ(c.position + c.velocity + c.acceleration + c.torque, 0) << c.first_violation;
  EXPECT_EQ(c.fallbacks, 0);
}

INSTANTIATE_TEST_SUITE_P(Schemes, NetworkClosedLoop,
                         ::testing::Values(Run{"paper", "man"}, Run{"paper", "mke"},
                                           Run{"paper", "mvn"}),
                         RunName);

class NetworkImplicitClosedLoop : public ::testing::TestWithParam<Run> {};

// The implicit-Euler network (the default integrator, docs/SOLVER.md "The paper's two methods
// in real time") at the documented gamma = 1e6, accepted up to residual 1e-3: every QP scheme
// on short versions of paper and tool (1.5 s, the line scaled by 0.15 so the speeds stay those
// of the full task; 0.2 s hold), Bullet plant. EE error <= 1e-4 m (forward kinematics of the
// measured q against the task, in this test), no URDF limit violated, no fallback. Ticks whose
// network residual is above 1e-3 are relaxed by the soft-task layer's discrete method (status
// task_relaxed): recorded, not asserted (tool MTN: 413 of 10500 on the full run, 291 of 1700
// here, all in t = 0.2-1.04 s; the other nine: <= 46 of 10500).
TEST_P(NetworkImplicitClosedLoop, AllSchemesAtTheDocumentedGamma) {
  Scenario s = WithSolver(GetParam().scenario,
                          "method = \"network\"\ngamma = 1e6\ninaccurate_tolerance = 1e-3\n");
  s.scheme = GetParam().scheme;
  s.duration = 1.5;
  s.hold = 0.2;
  s.line_delta *= 0.15;
  const LoopCheck c = RunAndCheck(s);
  EXPECT_TRUE(c.completed);
  EXPECT_LE(c.ee_max, 1e-4);
  EXPECT_EQ(c.position + c.velocity + c.acceleration + c.torque, 0) << c.first_violation;
  EXPECT_EQ(c.fallbacks, 0);
  // Not asserted (no independent bound): how many ticks used the network's own output.
  const int used = (c.statuses.count("solved") ? c.statuses.at("solved") : 0) +
                   (c.statuses.count("inaccurate") ? c.statuses.at("inaccurate") : 0);
  RecordProperty("network_output_used_ticks", used);
  RecordProperty("ticks", c.ticks);
}

INSTANTIATE_TEST_SUITE_P(
    Schemes, NetworkImplicitClosedLoop,
    ::testing::Values(Run{"paper", "mtn"}, Run{"paper", "iwt"}, Run{"paper", "man"},
                      Run{"paper", "mke"}, Run{"paper", "mvn"}, Run{"tool", "mtn"},
                      Run{"tool", "iwt"}, Run{"tool", "man"}, Run{"tool", "mke"},
                      Run{"tool", "mvn"}),
    RunName);

}  // namespace
}  // namespace lvi::control
