// Scenario TOML: the shipped files parse; unknown keys, wrong types and bad values are
// ScenarioErrors naming the key.
#include "controller/control/scenario.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace lvi::control {
namespace {

const std::string kMinimal = R"(
name = "t"
q0 = [0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0]
duration = 10.0
line = { start = "fk", delta = [-0.8, 0.8, 0.0] }
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, LVI_SOURCE_DIR "/scenarios", "x.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

void ExpectError(const std::string& text, const std::string& needle) {
  const std::string msg = ErrorOf(text);
  ASSERT_FALSE(msg.empty()) << "no error for:\n" << text;
  EXPECT_NE(msg.find(needle), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "not one line: " << msg;
}

TEST(Scenario, MinimalDefaults) {
  const Scenario s = ParseScenario(kMinimal, ".", "m.toml");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.urdf, LVI_DEFAULT_URDF);
  EXPECT_EQ(s.frame, "wrist_center");
  EXPECT_EQ(s.scheme, "mtn");
  EXPECT_EQ(s.q0.size(), 6u);
  EXPECT_TRUE(s.line_start_fk);
  EXPECT_EQ(s.line_delta, Eigen::Vector3d(-0.8, 0.8, 0.0));
  EXPECT_DOUBLE_EQ(s.eta_p, 0.9);
  EXPECT_DOUBLE_EQ(s.mu_p, 20.0);
  EXPECT_DOUBLE_EQ(s.mu_v, 20.0);
  EXPECT_EQ(s.joint_limit_conversion, qp::JointLimitConversion::kPaper);
  EXPECT_DOUBLE_EQ(s.rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(s.hold, 0.0);
  EXPECT_DOUBLE_EQ(s.gains.task_kp, 0.0);
}

TEST(Scenario, ShippedFilesLoad) {
  for (const char* f : {"paper", "paper_exact", "tool", "limits"}) {
    const Scenario s = LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + f + ".toml");
    EXPECT_EQ(s.name, f);
    EXPECT_DOUBLE_EQ(s.duration, 10.0);
    EXPECT_NEAR(s.line_delta.norm(), 0.8 * std::sqrt(2.0), 1e-12);
    const model::Model m = LoadScenarioModel(s);
    EXPECT_EQ(m.nq, 6);
    EXPECT_NO_THROW(m.FrameId(s.frame));
  }
  const Scenario tool = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/tool.toml");
  EXPECT_EQ(tool.frame, "tool0");
}

TEST(Scenario, ExplicitStartAndEverySection) {
  const Scenario s = ParseScenario(R"(
name = "all"
urdf = "models/puma560/puma560.urdf"
frame = "tool0"
q0 = [0, 1, -2, 0, 0, 0]
duration = 5
hold = 0.25
rate_hz = 2000
scheme = "mvn"
[line]
start = [0.5, 0.0, 1.0]
delta = [0.1, 0.0, 0.0]
[bounds]
eta_p = 0.8
mu_p = 10
mu_v = 15
[gains]
task_kp = 1
task_kd = 2
velocity_task_kp = 3
joint_kp = 4
joint_kd = 5
hold_kd = 6
self_motion_damping = 7
[limits]
qd_scale = 0.5
qdd_max = [1, 2, 3, 4, 5, 6]
[solver]
tolerance = 1e-10
max_iterations = 500
method = "active_set"
warm_start = false
)", "/nonexistent", "all.toml");
  EXPECT_EQ(s.urdf, LVI_SOURCE_DIR "/models/puma560/puma560.urdf");  // repo-root fallback
  EXPECT_FALSE(s.line_start_fk);
  EXPECT_EQ(s.line_start, Eigen::Vector3d(0.5, 0.0, 1.0));
  EXPECT_DOUBLE_EQ(s.hold, 0.25);
  EXPECT_DOUBLE_EQ(s.total_time(), 5.25);
  EXPECT_DOUBLE_EQ(s.rate_hz, 2000.0);
  EXPECT_EQ(s.scheme, "mvn");
  EXPECT_DOUBLE_EQ(s.eta_p, 0.8);
  EXPECT_DOUBLE_EQ(s.gains.velocity_task_kp, 3.0);
  EXPECT_DOUBLE_EQ(s.gains.hold_kd, 6.0);
  EXPECT_DOUBLE_EQ(s.gains.self_motion_damping, 7.0);
  EXPECT_EQ(s.limits.qdd_max.values.size(), 6u);
  EXPECT_EQ(s.solver.max_iterations, 500);
  EXPECT_FALSE(s.solver.warm_start);
  EXPECT_DOUBLE_EQ(s.solver.tolerance, 1e-10);

  model::Model m = model::LoadUrdfFile(s.urdf);
  const Eigen::VectorXd qd0 = m.qd_max;
  ApplyLimits(s.limits, m);
  EXPECT_TRUE(m.qd_max.isApprox(0.5 * qd0));
  EXPECT_DOUBLE_EQ(m.qdd_max[5], 6.0);
}

TEST(Scenario, UnknownKeysAreNamed) {
  ExpectError(kMinimal + "bogus = 1\n", "key 'bogus'");
  ExpectError(kMinimal + "[gains]\ntask_kq = 1\n", "key 'gains.task_kq'");
  ExpectError(kMinimal + "[limits]\nqd_maxx = 1\n", "key 'limits.qd_maxx'");
  ExpectError(kMinimal + "[solver]\ntol = 1\n", "key 'solver.tol'");
  ExpectError(kMinimal + "[bounds]\neta = 1\n", "key 'bounds.eta'");
  ExpectError(kMinimal + "[extra]\n", "key 'extra'");
}

TEST(Scenario, WrongTypesAreNamed) {
  ExpectError(R"(name = 3)", "key 'name': expected a string, got integer");
  ExpectError(kMinimal + "hold = \"long\"\n", "key 'hold': expected a number, got string");
  ExpectError(kMinimal + "[gains]\ntask_kp = [1]\n", "key 'gains.task_kp': expected a number, got array");
  ExpectError(kMinimal + "[solver]\nwarm_start = 1\n", "key 'solver.warm_start': expected a boolean");
  ExpectError(kMinimal + "[solver]\nmax_iterations = 1.5\n", "key 'solver.max_iterations': expected an integer");
  ExpectError(R"(name = "t"
q0 = [0, "a"]
duration = 1
[line]
delta = [0, 0, 0])", "key 'q0[1]'");
  ExpectError(R"(name = "t"
q0 = [0]
duration = 1
line = 3)", "key 'line': expected a table");
}

TEST(Scenario, JointLimitConversion) {
  EXPECT_EQ(ParseScenario(kMinimal + "[bounds]\njoint_limit_conversion = \"cascaded\"\n").joint_limit_conversion,
            qp::JointLimitConversion::kCascaded);
  EXPECT_EQ(ParseScenario(kMinimal + "[bounds]\njoint_limit_conversion = \"paper\"\n").joint_limit_conversion,
            qp::JointLimitConversion::kPaper);
  const std::string bad = kMinimal + "[bounds]\njoint_limit_conversion = \"damped\"\n";
  ExpectError(bad, "key 'bounds.joint_limit_conversion'");
  ExpectError(bad, "\"paper\" or \"cascaded\"");
  ExpectError(bad, "\"damped\"");
  ExpectError(kMinimal + "[bounds]\njoint_limit_conversion = 1\n", "expected a string");
}

TEST(Scenario, BadValuesAreNamed) {
  ExpectError(kMinimal + "scheme = \"fastest\"\n", "key 'scheme': unknown scheme \"fastest\"");
  ExpectError(kMinimal + "rate_hz = 20000\n", "key 'rate_hz'");
  ExpectError(kMinimal + "hold = -1\n", "key 'hold': expected a value >= 0");
  ExpectError(kMinimal + "[bounds]\neta_p = 1.5\n", "key 'bounds.eta_p'");
  ExpectError(kMinimal + "[bounds]\nmu_p = 0\n", "key 'bounds.mu_p'");
  ExpectError(kMinimal + "[limits]\nqd_scale = -1\n", "key 'limits.qd_scale'");
  ExpectError(kMinimal + "[solver]\nmethod = \"magic\"\n", "key 'solver.method'");
  ExpectError(kMinimal + "[gains]\njoint_kd = -3\n", "key 'gains.joint_kd'");
  ExpectError(kMinimal + "frame = \"\"\n", "key 'frame'");
  ExpectError(kMinimal + "urdf = \"\"\n", "key 'urdf'");
  ExpectError(kMinimal + "duration2 = nan\n", "key 'duration2'");
  ExpectError(R"(name = "t"
q0 = [0]
duration = nan
[line]
delta = [0, 0, 0])", "key 'duration': expected a finite number");
}

TEST(Scenario, LineSection) {
  const std::string head = "name = \"t\"\nq0 = [0]\nduration = 1\n";
  ExpectError(head + "[line]\nstart = \"ik\"\ndelta = [0,0,0]\n", "key 'line.start'");
  ExpectError(head + "[line]\nstart = [1, 2]\ndelta = [0,0,0]\n", "key 'line.start': expected 3 numbers");
  ExpectError(head + "[line]\nstart = \"fk\"\n", "key 'line.delta': missing");
  ExpectError(head + "[line]\ndelta = [0,0,0]\nend = 1\n", "key 'line.end'");
}

TEST(Scenario, MissingRequiredKeys) {
  ExpectError("q0 = [0]\nduration = 1\n[line]\ndelta = [0,0,0]\n", "key 'name': missing");
  ExpectError("name = \"a\"\nduration = 1\n[line]\ndelta = [0,0,0]\n", "key 'q0': missing");
  ExpectError("name = \"a\"\nq0 = [0]\n[line]\ndelta = [0,0,0]\n", "key 'duration': missing");
  ExpectError("name = \"a\"\nq0 = [0]\nduration = 1\n", "key 'line': missing");
}

TEST(Scenario, SyntaxErrorAndMissingFile) {
  const std::string msg = ErrorOf("name = \"t\nq0 = [");
  EXPECT_NE(msg.find("TOML syntax error at line"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_THROW(LoadScenarioFile("/nonexistent/x.toml"), ScenarioError);
  Scenario s = ParseScenario(kMinimal, ".", "m.toml");
  s.urdf = "/nonexistent/robot.urdf";
  EXPECT_THROW(LoadScenarioModel(s), ScenarioError);
}

TEST(Scenario, LimitOverridesChecked) {
  model::Model m = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const model::Model orig = m;
  LimitOverrides l;
  l.qd_max.values = {1, 2, 3};  // wrong length
  EXPECT_THROW(ApplyLimits(l, m), ScenarioError);
  l = LimitOverrides();
  l.q_scale.values = {0.5};
  m = orig;
  ApplyLimits(l, m);
  for (int i = 0; i < m.nq; ++i) {
    const double mid = 0.5 * (orig.q_min[i] + orig.q_max[i]);
    EXPECT_NEAR(m.q_max[i] - mid, 0.5 * (orig.q_max[i] - mid), 1e-12);
    EXPECT_NEAR(m.q_min[i] - mid, 0.5 * (orig.q_min[i] - mid), 1e-12);
  }
  l = LimitOverrides();
  l.q_min.values = {3.0};
  l.q_max.values = {1.0};
  m = orig;
  EXPECT_THROW(ApplyLimits(l, m), ScenarioError);
  l = LimitOverrides();
  l.tau_scale.values = {0.5, 0.5, 0.5, 0.5, 0.5, 1.0};
  m = orig;
  ApplyLimits(l, m);
  EXPECT_DOUBLE_EQ(m.tau_max[0], 0.5 * orig.tau_max[0]);
  EXPECT_DOUBLE_EQ(m.tau_max[5], orig.tau_max[5]);
}

}  // namespace
}  // namespace lvi::control
