// The paper's claims on our scenarios, through the in-process simulator (lvi_sim_core, direct
// transport, no clock in the loop: every number below is a pure function of the inputs).
//
// Not duplicated here: tests/integration/closed_loop_memq_test.cc already runs every QP scheme
// on the paper scenario (EE error <= 1e-4 m, no violation of the URDF limits).
//
//   * the conventional MTN on the paper scenario, as measured: it does NOT diverge within the
//     10.5 s run (the paper: fails at t = 6.2 s), tracks within 1e-4 m, but drives wrist joint 5
//     past its -100 deg position limit within the first 1.2 s;
//   * the conventional MTN on the tool scenario (all six joints redundant): diverges early;
//     the five QP schemes complete it (with the cascaded conversion and self-motion damping);
//   * tool_exact (the paper's schemes exactly at tool0), as measured: MTN and IWT turn
//     infeasible within the first second (the soft task relaxes them; joint 5 is at its stop by
//     then), MAN drifts into joint 5's stop;
//   * the limits scenario (tool0, joint 3 at 0.2 rad/s), judged against the SCENARIO's
//     tightened limits (the summary's counts use the URDF's): the QP schemes keep them, the
//     conventional ones do not; MAN, MKE, MVN complete with the bound active on a sizable share
//     of the task, MTN and IWT turn infeasible mid-task and finish relaxed (as measured).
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
#include "tools/lvi_sim/sim_runner.h"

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

TEST(PaperConventionalMtn, DoesNotDivergeButPassesTheWristPositionLimit) {
  const SimResult r = RunSim(Load("paper", "conventional_mtn"), Quiet());
  const nlohmann::json& j = r.summary;
  std::printf("[ paper ] %s\n", SummaryLine(j).c_str());
  // As measured: no divergence over the whole 10.5 s (task + hold), so no failure at ~6.2 s.
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(j["diverged"].get<bool>()) << j["divergence_reason"];
  EXPECT_TRUE(j["divergence_time_s"].is_null());
  EXPECT_LE(j["ee_error_max_m"].get<double>(), 1e-4);
  // ... but the null-space motion takes joint 5 (index 4) past its position limit at t in
  // [0.8, 1.2] s (measured: 0.912 s from q0 = (0, pi/6, -2 pi/3, 0, 0, 0); 1.09 s from docs/PUMA560.md's q0).
  int joint = -1;
  const double t = FirstViolation(j, "position", &joint);
  EXPECT_EQ(joint, 4);
  EXPECT_GE(t, 0.8);
  EXPECT_LE(t, 1.2);
  EXPECT_GT(j["limit_violations"]["position"].get<int64_t>(), 0);
}

TEST(ToolConventionalMtn, DivergesWithinTheFirstSecond) {
  const SimResult r = RunSim(Load("tool", "conventional_mtn"), Quiet());
  const nlohmann::json& j = r.summary;
  std::printf("[ tool ] %s\n", SummaryLine(j).c_str());
  EXPECT_FALSE(r.completed);
  ASSERT_TRUE(j["diverged"].get<bool>());
  const double t = j["divergence_time_s"].get<double>();
  EXPECT_GE(t, 0.2);
  EXPECT_LE(t, 1.0);
  EXPECT_GT(j["limit_violations"]["velocity"].get<int64_t>(), 0);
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
TEST(ToolExact, PaperSchemesFailAtTheToolPoint) {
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
  // MAN: the self-motion drift takes joint 5 (index 4) into its stop late in the task
  // (measured: first position violation at t = 6.281 s).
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

// MAN, MKE, MVN finish the task on the bound: measured share of the task with joint 3 at
// >= 95 % of 0.2 rad/s: MAN 28.6 %, MKE 18.7 %, MVN 28.7 %.
using LimitsQpCompletes = LimitsScenario;
TEST_P(LimitsQpCompletes, FinishesWithTheBoundActive) {
  double ee = 0.0, share = 0.0;
  SimResult r;
  const Violations v = RunAndCount(&ee, &share, &r);
  EXPECT_EQ(v.total(), 0);
  EXPECT_TRUE(r.completed);
  EXPECT_LE(ee, 1e-4);
  std::printf("[ limits ] %s: velocity bound share %.3f\n", GetParam().scheme, share);
  EXPECT_GE(share, 0.15);
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsQpCompletes,
                         ::testing::Values(Case{"limits", "man"}, Case{"limits", "mke"}, Case{"limits", "mvn"}),
                         CaseName);

// As measured: MTN and IWT park wrist joint 5 at its critical position (scenarios/tool.toml),
// and with joint 3 on its bound the QP turns infeasible mid-task (first infeasible tick:
// MTN 2.704 s, IWT 3.399 s). Before the soft task the fallback held the arm and the path was
// lost (error 0.99 / 0.88 m); now those ticks are relaxed and every scenario limit still holds.
// Regression values (measured): 3522 / 2354 relaxed ticks, error max 0.101 / 0.051 m.
using LimitsQpInfeasible = LimitsScenario;
TEST_P(LimitsQpInfeasible, TurnsInfeasibleMidTask) {
  double ee = 0.0;
  SimResult r;
  const Violations v = RunAndCount(&ee, nullptr, &r);
  EXPECT_EQ(v.total(), 0);
  EXPECT_EQ(r.fallbacks, 0);
  EXPECT_EQ(StatusCount(r.summary, "infeasible"), 0);
  EXPECT_GT(StatusCount(r.summary, "task_relaxed"), 2000);
  const int64_t solved = StatusCount(r.summary, "solved");
  EXPECT_GE(solved, 2000);  // i.e. the first 2 s solved (measured 6978 / 8146 solved ticks)
  EXPECT_LT(ee, 0.15);      // the hold lost the path (0.99 / 0.88 m)
}
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsQpInfeasible,
                         ::testing::Values(Case{"limits", "mtn"}, Case{"limits", "iwt"}), CaseName);

using LimitsConventional = LimitsScenario;
TEST_P(LimitsConventional, BreaksTheScenarioLimits) {
  const Violations v = RunAndCount();
  EXPECT_GT(v.velocity, 0);
}
// As measured: the conventional MTN diverges at 0.36 s; pinv MAN and pinv MVN track the line
// but need up to 0.33 rad/s on joint 3 (~2 800 ticks over 0.2 rad/s).
INSTANTIATE_TEST_SUITE_P(Conventional, LimitsConventional,
                         ::testing::Values(Case{"limits", "conventional_mtn"}, Case{"limits", "pinv_man"},
                                           Case{"limits", "pinv_mvn"}),
                         CaseName);

}  // namespace
}  // namespace lvi::tools
