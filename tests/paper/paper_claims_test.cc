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
//   * the limits scenarios, judged against the SCENARIO's tightened limits (the summary's
//     counts use the URDF's): the QP schemes keep them, the conventional ones do not
//     (limits: wrist_center, joints 1-3 tightened; limits_tool: tool0, joint 3 at 0.2 rad/s).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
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
  // [0.8, 1.2] s (measured: 0.912 s from q0 = (0, pi/6, -2 pi/3, 0, 0, 0); 1.09 s from puma560.md's q0).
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

class LimitsScenario : public ::testing::TestWithParam<Case> {
 protected:
  // Runs the case, returns the violations of the scenario's limits; *ee gets the EE error max.
  Violations RunAndCount(double* ee = nullptr) {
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
    const Csv csv = ReadCsv(s.csv_path);
    fs::remove_all(dir);
    EXPECT_GE(csv.Col("qdd0_rad_s2"), 0);
    const Violations v = AgainstScenarioLimits(csv, control::LoadScenarioModel(sc));
    EXPECT_EQ(v.rows, r.ticks) << scheme;
    std::printf("[ %s ] %s: scenario-limit violations p/v/a/t = %lld/%lld/%lld/%lld\n", GetParam().scenario,
                scheme.c_str(), static_cast<long long>(v.position), static_cast<long long>(v.velocity),
                static_cast<long long>(v.acceleration), static_cast<long long>(v.torque));
    return v;
  }
};

// The scenario's limits must really be tighter than the URDF's, or the tests prove nothing.
TEST(LimitsScenarioFiles, TightenTheUrdfLimits) {
  for (const char* name : {"limits", "limits_tool"}) {
    const control::Scenario sc = Load(name, "mvn");
    const model::Model tight = control::LoadScenarioModel(sc);
    const model::Model urdf = model::LoadUrdfFile(sc.urdf);
    EXPECT_LT(tight.qd_max.sum() + tight.qdd_max.sum(), urdf.qd_max.sum() + urdf.qdd_max.sum()) << name;
  }
}

using LimitsQp = LimitsScenario;
TEST_P(LimitsQp, KeepsTheScenarioLimitsWithinTolerance) {
  double ee = 0.0;
  const Violations v = RunAndCount(&ee);
  EXPECT_EQ(v.total(), 0);
  EXPECT_LE(ee, 1e-4);
}
// As measured. limits_tool (tool0, joint 3 at 0.2 rad/s): mtn and iwt are left out (the
// acceleration-level QP turns infeasible early and the fallback loses the path, as on the tool
// scenario; docs/RESULTS.md).
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsQp,
                         ::testing::Values(Case{"limits", "mtn"}, Case{"limits", "iwt"}, Case{"limits", "man"},
                                           Case{"limits", "mke"},
                                           Case{"limits", "mvn"}, Case{"limits_tool", "man"},
                                           Case{"limits_tool", "mke"}, Case{"limits_tool", "mvn"}),
                         CaseName);

using LimitsConventional = LimitsScenario;
TEST_P(LimitsConventional, BreaksTheScenarioLimits) {
  const Violations v = RunAndCount();
  EXPECT_GT(v.total(), 0);
}
// As measured: on limits (wrist_center) the pseudoinverse MAN/MVN need less than the tightened
// limits, so only the conventional MTN breaks them; on limits_tool all three do.
INSTANTIATE_TEST_SUITE_P(Conventional, LimitsConventional,
                         ::testing::Values(Case{"limits", "conventional_mtn"},
                                           Case{"limits_tool", "conventional_mtn"},
                                           Case{"limits_tool", "pinv_man"}, Case{"limits_tool", "pinv_mvn"}),
                         CaseName);

}  // namespace
}  // namespace lvi::tools
