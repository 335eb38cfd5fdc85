// The paper's claims on our scenarios, through the in-process simulator (lvi_sim_core, direct
// transport, no clock in the loop: every number below is a pure function of the inputs).
//
// Not duplicated here: tests/integration/closed_loop_memq_test.cc already runs every QP scheme
// on the paper scenario (EE error <= 1e-4 m, no violation of the URDF limits).
//
// Two kinds of test, kept apart by name:
//   * claims, each with a bound that does not come from our own measurement: the URDF's or the
//     scenario's limits, the 1e-4 m tracking bound of the issue, "completes"/"diverges", and
//     comparisons inside one run (a QP scheme against the conventional scheme it replaces);
//   * suites named Regression*: values pinned from our own measured runs (docs/RESULTS.md) -
//     the first-violation windows, the divergence window, the infeasible-tick counts, "the
//     conventional MTN does not diverge on the paper scenario" (the paper: it fails at 6.2 s).
//     They guard the reproduction's documented findings against unnoticed change; a deliberate
//     fix may move them, and then they are re-measured and re-pinned with docs/RESULTS.md, not
//     read as the paper being wrong or right.
// Since the soft task (qp/soft_task.h) an infeasible QP tick is relaxed inside the
// joint box instead of held: the Regression* values of tool_exact and limits are those measured
// with it.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "sim/sim_runner.h"

namespace lvi::tools {
namespace {

namespace fs = std::filesystem;

control::Scenario Load(const std::string& name, const std::string& scheme) {
  control::Scenario s = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/" + name + ".toml");
  s.scheme = scheme;
  return s;
}

SimSettings Quiet() {
  SimSettings s;
  s.measure_timing = false;
  return s;
}

// Earliest first_time_s over the joints of one kind in summary.limit_details, or -1.
double FirstViolation(const nlohmann::json& summary, const std::string& kind, int* joint = nullptr) {
  double first = -1.0;
  const auto& arr = summary.at("limit_details").at(kind);
  for (size_t i = 0; i < arr.size(); ++i) {
    if (arr[i].at("first_time_s").is_null()) continue;
    const double t = arr[i]["first_time_s"].get<double>();
    if (first < 0.0 || t < first) {
      first = t;
      if (joint) *joint = static_cast<int>(i);
    }
  }
  return first;
}

// summary["solver_status_counts"][status], 0 when absent.
int64_t StatusCount(const nlohmann::json& summary, const char* status) {
  const nlohmann::json& counts = summary.at("solver_status_counts");
  return counts.contains(status) ? counts.at(status).get<int64_t>() : 0;
}

// The conventional (pseudoinverse) MTN ignores the joint limits, the QP MTN keeps them: on the
// same scenario the conventional one breaks a URDF position limit and the QP one does not.
TEST(PaperConventionalMtn, BreaksAPositionLimitTheQpMtnKeeps) {
  const SimResult conv = RunSim(Load("paper", "conventional_mtn"), Quiet());
  const SimResult qp = RunSim(Load("paper", "mtn"), Quiet());
  std::printf("[ paper ] %s\n[ paper ] %s\n", SummaryLine(conv.summary).c_str(), SummaryLine(qp.summary).c_str());
  EXPECT_GT(conv.summary["limit_violations"]["position"].get<int64_t>(), 0);
  EXPECT_TRUE(qp.completed);
  for (const char* kind : {"position", "velocity", "acceleration", "torque"})
    EXPECT_EQ(qp.summary["limit_violations"][kind].get<int64_t>(), 0) << kind;
}

// Regression (measured, docs/RESULTS.md): no divergence over the whole 10.5 s (task + hold), so
// no failure at ~6.2 s as in the paper, tracking within 1e-4 m, and the null-space motion takes
// joint 5 (index 4) past its position limit at t in [0.8, 1.2] s (measured: 0.912 s from
// q0 = (0, pi/6, -2 pi/3, 0, 0, 0); 1.09 s from docs/PUMA560.md's q0).
TEST(RegressionPaperConventionalMtn, DoesNotDivergeAndPassesJoint5LimitNear0p9s) {
  const SimResult r = RunSim(Load("paper", "conventional_mtn"), Quiet());
  const nlohmann::json& j = r.summary;
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(j["diverged"].get<bool>()) << j["divergence_reason"];
  EXPECT_TRUE(j["divergence_time_s"].is_null());
  EXPECT_LE(j["ee_error_max_m"].get<double>(), 1e-4);
  int joint = -1;
  const double t = FirstViolation(j, "position", &joint);
  EXPECT_EQ(joint, 4);
  EXPECT_GE(t, 0.8);
  EXPECT_LE(t, 1.2);
}

// At the tool point (all six joints redundant) the conventional MTN diverges before the task
// ends (the paper's Fig. 3: it fails), breaking a velocity limit on the way.
TEST(ToolConventionalMtn, DivergesBeforeTheTaskEnds) {
  const control::Scenario sc = Load("tool", "conventional_mtn");
  const SimResult r = RunSim(sc, Quiet());
  const nlohmann::json& j = r.summary;
  std::printf("[ tool ] %s\n", SummaryLine(j).c_str());
  EXPECT_FALSE(r.completed);
  ASSERT_TRUE(j["diverged"].get<bool>());
  EXPECT_LT(j["divergence_time_s"].get<double>(), sc.duration);
  EXPECT_GT(j["limit_violations"]["velocity"].get<int64_t>(), 0);
}

// Regression (measured: 0.36 s): the divergence comes within the first second.
TEST(RegressionToolConventionalMtn, DivergesWithinTheFirstSecond) {
  const SimResult r = RunSim(Load("tool", "conventional_mtn"), Quiet());
  ASSERT_TRUE(r.summary["diverged"].get<bool>());
  const double t = r.summary["divergence_time_s"].get<double>();
  EXPECT_GE(t, 0.2);
  EXPECT_LE(t, 1.0);
}

TEST(ToolQp, EverySchemeCompletesWithinTheLimits) {
  for (const char* scheme : {"mtn", "iwt", "man", "mke", "mvn"}) {
    const SimResult r = RunSim(Load("tool", scheme), Quiet());
    const nlohmann::json& j = r.summary;
    std::printf("[ tool ] %s\n", SummaryLine(j).c_str());
    EXPECT_TRUE(r.completed) << scheme;
    EXPECT_LE(j["ee_error_max_m"].get<double>(), 1e-4) << scheme;
    for (const char* kind : {"position", "velocity", "acceleration", "torque"})
      EXPECT_EQ(j["limit_violations"][kind].get<int64_t>(), 0) << scheme << " " << kind;
  }
}

// As measured (scenarios/tool_exact.toml: eq. 14 as written, no self-motion damping).
// MTN and IWT: eq. (14)'s undamped spring lets wrist joint 5 (index 4) run into its stop at
// t = 0.687 s / 0.747 s (the same first violations as before the soft task); the QP turns infeasible
// there. Before the soft task the controller held the arm and lost the path (error 1.14 m);
// now every infeasible tick is relaxed and the arm stays within centimetres of the line, with
// joint 5 against its stop. Regression values (measured, not a bound from elsewhere).
TEST(RegressionToolExact, PaperSchemesFailAtTheToolPoint) {
  const std::pair<const char*, double> cases[] = {{"mtn", 0.687}, {"iwt", 0.747}};
  for (const auto& [scheme, first_violation_s] : cases) {
    const SimResult r = RunSim(Load("tool_exact", scheme), Quiet());
    const nlohmann::json& j = r.summary;
    std::printf("[ tool_exact ] %s\n", SummaryLine(j).c_str());
    EXPECT_EQ(StatusCount(j, "infeasible"), 0) << scheme;      // every infeasible tick relaxed
    EXPECT_GT(StatusCount(j, "task_relaxed"), 300) << scheme;  // measured 550 / 1316 of 10500
    EXPECT_EQ(r.fallbacks, 0) << scheme;
    EXPECT_GT(j["ee_error_max_m"].get<double>(), 1e-3) << scheme;  // measured 0.029 / 0.027 m
    EXPECT_LT(j["ee_error_max_m"].get<double>(), 0.1) << scheme;
    int joint = -1;
    const double t = FirstViolation(j, "position", &joint);
    EXPECT_EQ(joint, 4) << scheme;
    EXPECT_NEAR(t, first_violation_s, 0.01) << scheme;
  }
  const SimResult r = RunSim(Load("tool_exact", "man"), Quiet());
  std::printf("[ tool_exact ] %s\n", SummaryLine(r.summary).c_str());
  int joint = -1;
  const double t = FirstViolation(r.summary, "position", &joint);
  EXPECT_EQ(joint, 4);
  EXPECT_GE(t, 5.5);
  EXPECT_LE(t, 7.0);
}

// Per-tick rows of the CSV as numbers by column name (empty fields -> NaN).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int Col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
};

Csv ReadCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return csv;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) csv.header.push_back(f);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    std::string f;
    while (std::getline(ls, f, ',')) row.push_back(f.empty() ? std::nan("") : std::strtod(f.c_str(), nullptr));
    if (!line.empty() && line.back() == ',') row.push_back(std::nan(""));
    csv.rows.push_back(row);
  }
  return csv;
}

struct Violations {
  int64_t position = 0, velocity = 0, acceleration = 0, torque = 0, rows = 0;
  int64_t total() const { return position + velocity + acceleration + torque; }
};

// Ticks with some joint beyond the scenario model's limits (slack 1e-9, as the logger).
Violations AgainstScenarioLimits(const Csv& csv, const model::Model& m) {
  constexpr double kTol = 1e-9;
  Violations v;
  const int n = static_cast<int>(m.q_min.size());
  for (const auto& row : csv.rows) {
    ++v.rows;
    bool p = false, vel = false, a = false, t = false;
    for (int i = 0; i < n; ++i) {
      const std::string s = std::to_string(i);
      const double q = row.at(csv.Col("q" + s + "_rad"));
      const double qd = row.at(csv.Col("qd" + s + "_rad_s"));
      const double qdd = row.at(csv.Col("qdd" + s + "_rad_s2"));
      const double tau = row.at(csv.Col("tau_cmd" + s + "_nm"));
      p = p || q < m.q_min[i] - kTol || q > m.q_max[i] + kTol;
      vel = vel || std::abs(qd) > m.qd_max[i] + kTol;
      a = a || std::abs(qdd) > m.qdd_max[i] + kTol;  // NaN (first row) compares false
      t = t || std::abs(tau) > m.tau_max[i] + kTol;
    }
    v.position += p;
    v.velocity += vel;
    v.acceleration += a;
    v.torque += t;
  }
  return v;
}

struct Case {
  const char* scenario;
  const char* scheme;
};
std::string CaseName(const ::testing::TestParamInfo<Case>& i) {
  return std::string(i.param.scenario) + "_" + i.param.scheme;
}

// Share of the task's rows [0, T] with some joint at >= 95 % of the scenario's velocity limit.
double VelocityBoundShare(const Csv& csv, const model::Model& m, double duration) {
  const int n = static_cast<int>(m.qd_max.size());
  int64_t rows = 0, active = 0;
  for (const auto& row : csv.rows) {
    if (row.at(csv.Col("t_s")) > duration) break;
    ++rows;
    bool a = false;
    for (int i = 0; i < n; ++i) a = a || std::abs(row.at(csv.Col("qd" + std::to_string(i) + "_rad_s"))) >= 0.95 * m.qd_max[i];
    active += a;
  }
  return rows > 0 ? static_cast<double>(active) / static_cast<double>(rows) : 0.0;
}

class LimitsScenario : public ::testing::TestWithParam<Case> {
 protected:
  // Runs the case, returns the violations of the scenario's limits; *ee gets the EE error max,
  // *share the VelocityBoundShare, *result the summary.
  Violations RunAndCount(double* ee = nullptr, double* share = nullptr, SimResult* result = nullptr) {
    const std::string scheme = GetParam().scheme;
    const fs::path dir = fs::temp_directory_path() /
                         ("lvi_paper_" + std::string(GetParam().scenario) + "_" + scheme + "_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const control::Scenario sc = Load(GetParam().scenario, scheme);
    SimSettings s = Quiet();
    s.csv_path = (dir / "ticks.csv").string();
    const SimResult r = RunSim(sc, s);
    std::printf("[ %s ] %s\n", GetParam().scenario, SummaryLine(r.summary).c_str());
    if (ee) *ee = r.summary["ee_error_max_m"].get<double>();
    if (result) *result = r;
    const Csv csv = ReadCsv(s.csv_path);
    fs::remove_all(dir);
    EXPECT_GE(csv.Col("qdd0_rad_s2"), 0);
    const model::Model tight = control::LoadScenarioModel(sc);
    if (share) *share = VelocityBoundShare(csv, tight, sc.duration);
    const Violations v = AgainstScenarioLimits(csv, tight);
    EXPECT_EQ(v.rows, r.ticks) << scheme;
    std::printf("[ %s ] %s: scenario-limit violations p/v/a/t = %lld/%lld/%lld/%lld\n", GetParam().scenario,
                scheme.c_str(), static_cast<long long>(v.position), static_cast<long long>(v.velocity),
                static_cast<long long>(v.acceleration), static_cast<long long>(v.torque));
    return v;
  }
};

// The scenario's limits must really be tighter than the URDF's, or the tests prove nothing.
TEST(LimitsScenarioFiles, TightenTheUrdfLimits) {
  const control::Scenario sc = Load("limits", "mvn");
  const model::Model tight = control::LoadScenarioModel(sc);
  const model::Model urdf = model::LoadUrdfFile(sc.urdf);
  EXPECT_LT(tight.qd_max.sum() + tight.qdd_max.sum(), urdf.qd_max.sum() + urdf.qdd_max.sum());
}

// Every QP scheme keeps the tightened limits (MTN and IWT too, although they do not finish).
using LimitsQp = LimitsScenario;
TEST_P(LimitsQp, KeepsTheScenarioLimits) {
  const Violations v = RunAndCount();
  EXPECT_EQ(v.total(), 0);
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsQp,
                         ::testing::Values(Case{"limits", "mtn"}, Case{"limits", "iwt"}, Case{"limits", "man"},
                                           Case{"limits", "mke"}, Case{"limits", "mvn"}),
                         CaseName);

// MAN, MKE, MVN finish the task inside the scenario's limits, with the tightened bound active:
// their pseudoinverse counterparts need more than 0.2 rad/s on joint 3 for the same line
// (LimitsConventional below), so a QP solution that never touched the bound would break it.
using LimitsQpCompletes = LimitsScenario;
TEST_P(LimitsQpCompletes, FinishesWithTheBoundActive) {
  double ee = 0.0, share = 0.0;
  SimResult r;
  const Violations v = RunAndCount(&ee, &share, &r);
  EXPECT_EQ(v.total(), 0);
  EXPECT_TRUE(r.completed);
  EXPECT_LE(ee, 1e-4);
  std::printf("[ limits ] %s: velocity bound share %.3f\n", GetParam().scheme, share);
  EXPECT_GT(share, 0.0);
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsQpCompletes,
                         ::testing::Values(Case{"limits", "man"}, Case{"limits", "mke"}, Case{"limits", "mvn"}),
                         CaseName);

// Regression (measured share of the task with joint 3 at >= 95 % of 0.2 rad/s: MAN 28.6 %,
// MKE 18.7 %, MVN 28.7 %).
using RegressionLimitsBoundShare = LimitsScenario;
TEST_P(RegressionLimitsBoundShare, BoundActiveOnAtLeast15PercentOfTheTask) {
  double share = 0.0;
  RunAndCount(nullptr, &share, nullptr);
  EXPECT_GE(share, 0.15);
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, RegressionLimitsBoundShare,
                         ::testing::Values(Case{"limits", "man"}, Case{"limits", "mke"}, Case{"limits", "mvn"}),
                         CaseName);

// Regression (measured): MTN and IWT park wrist joint 5 at its critical position
// (scenarios/tool.toml), and with joint 3 on its bound the QP turns infeasible mid-task (first
// infeasible tick: MTN 2.704 s, IWT 3.399 s). Before the soft task the fallback held the arm and
// the path was lost (error 0.99 / 0.88 m); now those ticks are relaxed and every scenario limit
// still holds (measured: 3522 / 2354 relaxed ticks, error max 0.101 / 0.051 m).
using RegressionLimitsQpInfeasible = LimitsScenario;
TEST_P(RegressionLimitsQpInfeasible, TurnsInfeasibleMidTaskAndIsRelaxed) {
  double ee = 0.0;
  SimResult r;
  const Violations v = RunAndCount(&ee, nullptr, &r);
  EXPECT_EQ(v.total(), 0);
  EXPECT_EQ(r.fallbacks, 0);
  EXPECT_EQ(StatusCount(r.summary, "infeasible"), 0);
  EXPECT_GT(StatusCount(r.summary, "task_relaxed"), 2000);
  EXPECT_GE(StatusCount(r.summary, "solved"), 2000);  // the first 2 s solved
  EXPECT_LT(ee, 0.15);                                // the hold lost the path (0.99 / 0.88 m)
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, RegressionLimitsQpInfeasible,
                         ::testing::Values(Case{"limits", "mtn"}, Case{"limits", "iwt"}), CaseName);

using LimitsConventional = LimitsScenario;
TEST_P(LimitsConventional, BreaksTheScenarioLimits) {
  const Violations v = RunAndCount();
  EXPECT_GT(v.velocity, 0);
}
// The conventional schemes have no bounds and break the tightened velocity limit (measured: the
// conventional MTN diverges at 0.36 s; pinv MAN and pinv MVN track the line but need up to
// 0.33 rad/s on joint 3, ~2 800 ticks over 0.2 rad/s).
INSTANTIATE_TEST_SUITE_P(Conventional, LimitsConventional,
                         ::testing::Values(Case{"limits", "conventional_mtn"}, Case{"limits", "pinv_man"},
                                           Case{"limits", "pinv_mvn"}),
                         CaseName);

}  // namespace
}  // namespace lvi::tools
