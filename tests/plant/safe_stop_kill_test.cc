// The controller killed at the moment of highest joint speed of the paper's task, in process
// (tests/plant/kill_stop_run.h: controller core + Bullet plant core + the plant's watchdog and
// SafeStop in the order of its real-time loop). Bounds, stated independently of the output:
//   - the watchdog fires within 20 ms + one step of the last command;
//   - from the speed v_i measured when the hold takes over, joint i stops within
//     [v^2/(2 qdd_max) - v h, v^2/(2 qdd_max) + v h + 1e-4 rad] (URDF acceleration limits; h the
//     plant step; 1e-4 rad tracking allowance) and standstill is flagged within
//     max_i v_i/qdd_max_i + standstill_time + 20 ms;
//   - over the next 10 s it drifts <= 1e-3 rad (the goal), standstill is never lost;
//   - never a torque beyond the effort limit, never a plant acceleration beyond qdd_max
//     (1 + 1e-6), never a NaN.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "tests/plant/kill_stop_run.h"

namespace lvi::plant::testing {
namespace {

constexpr double kTrack = 1e-4;
constexpr double kDriftGoal = 1e-3;

control::Scenario Paper() {
  return control::LoadScenarioFile(std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml");
}

struct Bounds {
  int distance_misses = 0;   // joints outside the distance band
  bool drift_ok = true, time_ok = true;
};

Bounds Check(const KillStopResult& r, const model::Model& m, const SafeStopSettings& ss,
             bool expect) {
  Bounds b;
  const double h = r.dt;
  double t_opt = 0.0;
  for (int i = 0; i < r.n; ++i) t_opt = std::max(t_opt, std::fabs(r.qd_engage[i]) / m.qdd_max[i]);
  if (r.standstill_step < 0) {
    b.time_ok = b.drift_ok = false;
    b.distance_misses = r.n;
    return b;
  }
  const double t_ss = static_cast<double>(r.standstill_step - r.trip_step) * h;
  b.time_ok = t_ss <= t_opt + ss.standstill_time + 0.020;
  for (int i = 0; i < r.n; ++i) {
    const double v = std::fabs(r.qd_engage[i]), a = m.qdd_max[i];
    const double lo = v * v / (2 * a) - v * h, hi = v * v / (2 * a) + v * h + kTrack;
    const bool ok = r.stop_distance[i] >= lo && r.stop_distance[i] <= hi;
    b.distance_misses += !ok;
    b.drift_ok &= r.drift[i] <= kDriftGoal;
    if (expect) {
      EXPECT_TRUE(ok) << "joint " << i + 1 << ": distance " << r.stop_distance[i] << " outside ["
                      << lo << ", " << hi << "]";
      EXPECT_LE(r.drift[i], kDriftGoal) << "joint " << i + 1;
    }
  }
  if (expect) {
    EXPECT_TRUE(b.time_ok) << "standstill " << t_ss << " s after the trip, bound "
                           << t_opt + ss.standstill_time + 0.020;
  }
  return b;
}

class KillStopTest : public ::testing::TestWithParam<std::string> {};

TEST_P(KillStopTest, StopsWithinTheAccelerationLimitsAndHolds) {
  const control::Scenario sc = Paper();
  const model::Model m = model::LoadUrdfFile(sc.urdf);
  KillStopSettings ks;
  ks.scheme = GetParam();
  const KillStopResult r = RunKillStop(sc, ks);
  ASSERT_GE(r.cut_step, 1);
  ASSERT_GE(r.trip_step, r.cut_step);
  EXPECT_LE(static_cast<double>(r.trip_step - r.cut_step) * r.dt, ks.filter.watchdog_timeout + r.dt + 1e-9);
  ASSERT_GE(r.standstill_step, 0) << "no standstill";
  Check(r, m, ks.stop, true);
  EXPECT_LE(r.max_tau_ratio, 1.0);
  EXPECT_LE(r.max_qdd_ratio, 1.0 + 1e-6);
  EXPECT_EQ(r.nonfinite, 0);
  EXPECT_EQ(r.standstill_lost_steps, 0);
  // The run after standstill covered the full 10 s.
  EXPECT_GE(static_cast<double>(r.trace_t.size()) * r.dt,
            static_cast<double>(r.standstill_step - r.cut_step) * r.dt + 10.0);
  std::printf("[measured] %s: cut %.3f s, joint %d at %.4f rad/s; standstill %.0f ms after the trip; "
              "max stop distance %.3e rad; max drift %.2e rad\n",
              GetParam().c_str(), static_cast<double>(r.cut_step) * r.dt, r.peak_joint + 1,
              std::fabs(r.qd_cut[r.peak_joint]),
              static_cast<double>(r.standstill_step - r.trip_step) * r.dt * 1e3,
              r.stop_distance.maxCoeff(), r.drift.maxCoeff());
}

// MAN: the scenario's scheme. MTN: the fastest joint motion of the paper's task (the wrist,
// torque-free under MTN, reaches ~2.8 rad/s). MVN: velocity level.
INSTANTIATE_TEST_SUITE_P(PaperTask, KillStopTest, ::testing::Values("man", "mtn", "mvn"));

TEST(KillStopBoundsTest, ThePreviousDampingHoldFailsThem) {
  // The bounds can fail: the hold law before SafeStop (g - 10 qd) coasts far beyond what the
  // acceleration limits need (MAN: joint 1 at 0.5 rad/s, bound 1.3e-2 rad) and does not reach
  // standstill in time.
  const control::Scenario sc = Paper();
  const model::Model m = model::LoadUrdfFile(sc.urdf);
  KillStopSettings ks;
  ks.law = HoldLaw::kDamping;
  const KillStopResult r = RunKillStop(sc, ks);
  const Bounds b = Check(r, m, ks.stop, false);
  EXPECT_GT(b.distance_misses, 0);
  EXPECT_FALSE(b.time_ok);
}

TEST(KillStopBoundsTest, Deterministic) {
  const control::Scenario sc = Paper();
  KillStopSettings ks;
  ks.scheme = "mtn";
  const KillStopResult a = RunKillStop(sc, ks);
  const KillStopResult b = RunKillStop(sc, ks);
  ASSERT_EQ(a.trace_q.size(), b.trace_q.size());
  for (size_t i = 0; i < a.trace_q.size(); ++i) {
    ASSERT_EQ(std::memcmp(a.trace_q[i].data(), b.trace_q[i].data(), sizeof(double) * 6), 0) << i;
  }
}

}  // namespace
}  // namespace lvi::plant::testing
