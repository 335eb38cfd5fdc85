// SafeStop (plant/safe_stop.h) against the Bullet plant, no controller. The bounds are stated
// from the URDF's limits and the stop's specification, not from its output:
//   - a joint braking at no more than a_i = qdd_max_i from speed v covers at least
//     v^2 / (2 a_i) - v h (semi-implicit Euler with step h) and, time-optimal, at most
//     v^2 / (2 a_i) + v h + 1e-4 rad (one step at the entry speed plus a tracking allowance);
//   - it stops within T = max_i v_i / a_i; standstill() comes standstill_time later (+ 20 ms);
//   - then it holds: drift <= 1e-3 rad over 10 s (the goal);
//   - |tau_i| <= tau_max_i exactly, no NaN, |qdd_i| <= qdd_max_i (1 + 1e-6).
#include "plant/safe_stop.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"

namespace lvi::plant {
namespace {

constexpr double kH = 1e-3;           // plant step, s
constexpr double kTrack = 1e-4;       // rad, tracking allowance on the stopping distance
constexpr double kDriftGoal = 1e-3;   // rad over 10 s

Eigen::VectorXd Pose() {
  Eigen::VectorXd q(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  return q;
}

struct StopRun {
  Eigen::VectorXd q0, qd0, q_ss;
  int64_t ss_step = -1;               // first step with standstill()
  Eigen::VectorXd drift;              // after standstill, over `hold_s`
  double max_tau_ratio = 0.0, max_qdd_ratio = 0.0;
  int64_t nonfinite = 0, lost = 0;
  std::vector<double> taus;           // every torque, for determinism checks
  Eigen::VectorXd q_end, qd_end;
};

// Engages from (q0, qd0) in kSafe and runs until standstill + hold_s (or max_s).
// `stop_model` (default: m) is the model the stop uses; the plant is built from m.
StopRun RunStop(const model::Model& m, const PlantSettings& ps, const SafeStopSettings& ss,
                const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0, double hold_s = 10.0,
                double max_s = 3.0, const model::Model* stop_model = nullptr) {
  BulletPlant plant(m, ps);
  plant.Reset(q0, qd0);
  SafeStop stop(stop_model ? *stop_model : m, ps.dt, ss);
  StopRun r;
  r.q0 = q0;
  r.qd0 = qd0;
  r.drift = Eigen::VectorXd::Zero(m.nq);
  int64_t end = static_cast<int64_t>(std::llround(max_s / ps.dt));
  for (int64_t k = 0; k < end; ++k) {
    EXPECT_TRUE(stop.Step(Mode::kSafe, plant.q(), plant.qd()));
    const Eigen::VectorXd& tau = stop.tau();
    for (int i = 0; i < m.nq; ++i) {
      if (!std::isfinite(tau[i])) ++r.nonfinite;
      r.max_tau_ratio = std::max(r.max_tau_ratio, std::fabs(tau[i]) / m.tau_max[i]);
      r.taus.push_back(tau[i]);
    }
    if (stop.standstill() && r.ss_step < 0) {
      r.ss_step = k;
      r.q_ss = plant.q();
      end = k + static_cast<int64_t>(std::llround(hold_s / ps.dt)) + 1;
    }
    if (r.ss_step >= 0 && !stop.standstill()) ++r.lost;
    plant.Step(tau);
    for (int i = 0; i < m.nq; ++i) {
      r.max_qdd_ratio = std::max(r.max_qdd_ratio, std::fabs(plant.qdd()[i]) / m.qdd_max[i]);
      if (r.ss_step >= 0) r.drift[i] = std::max(r.drift[i], std::fabs(plant.q()[i] - r.q_ss[i]));
    }
  }
  r.q_end = plant.q();
  r.qd_end = plant.qd();
  return r;
}

double StopTime(const model::Model& m, const Eigen::VectorXd& qd0) {
  double t = 0.0;
  for (int i = 0; i < m.nq; ++i) t = std::max(t, std::fabs(qd0[i]) / m.qdd_max[i]);
  return t;
}

class SafeStopTest : public ::testing::Test {
 protected:
  SafeStopTest() : m_(model::LoadUrdfFile(LVI_DEFAULT_URDF)) {}
  model::Model m_;
  PlantSettings ps_;
  SafeStopSettings ss_;
};

TEST_F(SafeStopTest, BrakesEachJointAtItsAccelerationLimitThenHolds) {
  Eigen::VectorXd qd0(6);
  for (int i = 0; i < 6; ++i) qd0[i] = (i % 2 == 0 ? 0.9 : -0.9) * m_.qd_max[i];
  const StopRun r = RunStop(m_, ps_, ss_, Pose(), qd0);
  ASSERT_GE(r.ss_step, 0) << "no standstill";
  const double t_opt = StopTime(m_, qd0);
  EXPECT_LE(static_cast<double>(r.ss_step) * kH, t_opt + ss_.standstill_time + 0.020);
  for (int i = 0; i < 6; ++i) {
    const double v = std::fabs(qd0[i]), a = m_.qdd_max[i];
    const double d = std::fabs(r.q_ss[i] - r.q0[i]);
    EXPECT_GE(d, v * v / (2 * a) - v * kH) << "joint " << i + 1;
    EXPECT_LE(d, v * v / (2 * a) + v * kH + kTrack) << "joint " << i + 1;
    EXPECT_GT((r.q_ss[i] - r.q0[i]) * qd0[i], 0.0) << "joint " << i + 1 << " stopped backwards";
    EXPECT_LE(r.drift[i], kDriftGoal) << "joint " << i + 1;
  }
  EXPECT_LE(r.max_tau_ratio, 1.0);
  EXPECT_LE(r.max_qdd_ratio, 1.0 + 1e-6);
  EXPECT_EQ(r.nonfinite, 0);
  EXPECT_EQ(r.lost, 0);
  std::printf("[measured] 0.9 qd_max: standstill %.0f ms (T_opt %.0f ms + dwell %.0f ms), "
              "max drift %.2e rad, max |tau|/tau_max %.3f, max |qdd|/qdd_max %.6f\n",
              static_cast<double>(r.ss_step) * 1e3 * kH, t_opt * 1e3, ss_.standstill_time * 1e3,
              r.drift.maxCoeff(), r.max_tau_ratio, r.max_qdd_ratio);
}

TEST_F(SafeStopTest, SynchronizedStopIsAStraightLineInJointSpace) {
  ss_.synchronized = true;
  Eigen::VectorXd qd0(6);
  qd0 << 1.0, -0.5, 0.8, 2.0, -0.3, 1.2;
  const StopRun r = RunStop(m_, ps_, ss_, Pose(), qd0);
  ASSERT_GE(r.ss_step, 0);
  const double t = StopTime(m_, qd0);  // every joint stops at the slowest joint's time
  for (int i = 0; i < 6; ++i) {
    const double v = std::fabs(qd0[i]);
    EXPECT_NEAR(std::fabs(r.q_ss[i] - r.q0[i]), v * t / 2, v * kH + kTrack) << "joint " << i + 1;
    EXPECT_LE(r.drift[i], kDriftGoal);
  }
  EXPECT_LE(r.max_qdd_ratio, 1.0 + 1e-6);
  EXPECT_LE(r.max_tau_ratio, 1.0);
}

TEST_F(SafeStopTest, HoldsAtRestFromWaiting) {
  // kWaiting at start-up: engaged at rest, straight into the hold.
  for (const double q2 : {0.0, 0.7, 1.5}) {
    Eigen::VectorXd q = Pose();
    q[1] = q2;
    BulletPlant plant(m_, ps_);
    plant.Reset(q, Eigen::VectorXd::Zero(6));
    SafeStop stop(m_, kH, ss_);
    double drift = 0.0;
    int64_t first_ss = -1;
    for (int k = 0; k < 10000; ++k) {
      stop.Step(Mode::kWaiting, plant.q(), plant.qd());
      if (k == 0) {
        EXPECT_EQ(stop.phase(), StopPhase::kHolding);
      }
      if (stop.standstill() && first_ss < 0) first_ss = k;
      plant.Step(stop.tau());
      drift = std::max(drift, (plant.q() - q).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(drift, kDriftGoal) << "q2 = " << q2;
    // The dwell: standstill after standstill_time in the band, not before.
    EXPECT_EQ(first_ss, std::llround(ss_.standstill_time / kH) - 1) << "q2 = " << q2;
  }
}

TEST_F(SafeStopTest, StopsAndHoldsWhenThePlantIsNotTheModel) {
  // The stop's model off from the plant: link masses 5 % high (gravity compensation off by 5 %),
  // rotor inertia 20 % high or low. The profile is tracked less exactly, but the arm still stops,
  // holds and stays within the torque limits (the acceleration bound is not claimed here).
  // Not variants: a plant without rotor inertia at all (the wrists' H is then ~1/100 of the
  // model's, and the computed-torque loop gain kd h H_model / H_plant exceeds 2: unstable), and
  // friction: the plant's regularised Coulomb friction chatters at ~1e-2 rad/s at 1 ms steps
  // even under exact gravity compensation (docs/PLANT.md), so no law reaches a 1e-3 rad/s
  // standstill on it.
  Eigen::VectorXd qd0(6);
  qd0 << 1.0, -1.0, 1.0, -2.0, 2.0, -2.0;
  const char* names[] = {"stop model masses +5 %", "stop model rotor inertia +20 %",
                         "stop model rotor inertia -20 %"};
  for (int variant = 0; variant < 3; ++variant) {
    model::Model off = m_;
    if (variant == 0) {
      for (double& mass : off.mass) mass *= 1.05;
    } else {
      off.armature *= variant == 1 ? 1.2 : 0.8;
    }
    const StopRun r = RunStop(m_, ps_, ss_, Pose(), qd0, 10.0, 3.0, &off);
    ASSERT_GE(r.ss_step, 0) << names[variant] << ": qd_end " << r.qd_end.transpose();
    EXPECT_LE(static_cast<double>(r.ss_step) * kH, 1.0) << names[variant];
    EXPECT_LE(r.drift.maxCoeff(), kDriftGoal) << names[variant];
    EXPECT_LE(r.max_tau_ratio, 1.0);
    EXPECT_EQ(r.nonfinite, 0);
    std::printf("[measured] %s: standstill %.0f ms, max drift %.2e rad, max |q_end - q0| %.3f rad\n",
                names[variant], static_cast<double>(r.ss_step) * kH * 1e3, r.drift.maxCoeff(),
                (r.q_end - r.q0).cwiseAbs().maxCoeff());
  }
}

TEST_F(SafeStopTest, TorqueNeverExceedsTheEffortLimit) {
  // On the PUMA560 the acceleration clamp keeps H qdd + c + g inside the effort limits; with a
  // tenth of the effort (gravity alone then exceeds it on joint 2) the law must clamp.
  model::Model weak = m_;
  weak.tau_max *= 0.1;
  SafeStop stop(weak, kH, ss_);
  const Eigen::VectorXd q = Pose();
  stop.Engage(q, Eigen::VectorXd::Zero(6));
  Eigen::VectorXd far = q + Eigen::VectorXd::Constant(6, 0.5);
  Eigen::VectorXd qd = Eigen::VectorXd::Constant(6, -3.0);
  const Eigen::VectorXd& tau = stop.Torque(far, qd);
  int at_limit = 0;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(std::isfinite(tau[i]));
    EXPECT_LE(std::fabs(tau[i]), weak.tau_max[i]);
    at_limit += std::fabs(tau[i]) == weak.tau_max[i];
  }
  EXPECT_GT(at_limit, 0);
  EXPECT_EQ(stop.clamped_steps(), 1);
  // A start well beyond the velocity limits still ends in a hold, torque within limits.
  const StopRun r = RunStop(m_, ps_, ss_, Pose(), 3.0 * m_.qd_max, 2.0, 5.0);
  ASSERT_GE(r.ss_step, 0);
  EXPECT_LE(r.max_tau_ratio, 1.0);
  EXPECT_EQ(r.nonfinite, 0);
  EXPECT_LE(r.drift.maxCoeff(), kDriftGoal);
}

TEST_F(SafeStopTest, WithoutAccelerationLimitsBrakesOnHalfTheEffort) {
  model::Model m = m_;
  m.qdd_max.setConstant(std::numeric_limits<double>::infinity());
  SafeStop stop(m, kH, ss_);
  const Eigen::VectorXd q = Pose();
  Eigen::VectorXd qd0 = Eigen::VectorXd::Constant(6, 1.0);
  stop.Engage(q, qd0);
  model::Data d(m);
  model::ComputeMassMatrix(m, d, q);
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(stop.deceleration()[i], 0.5 * m.tau_max[i] / d.H(i, i));
  }
  BulletPlant plant(m_, ps_);
  plant.Reset(q, qd0);
  for (int k = 0; k < 2000; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    for (int i = 0; i < 6; ++i) ASSERT_LE(std::fabs(stop.tau()[i]), m.tau_max[i]);
    plant.Step(stop.tau());
  }
  EXPECT_TRUE(stop.standstill());
  // Neither limit (a URDF without effort or acceleration limits): a one-step stop, finite.
  model::Model bare = m;
  bare.tau_max.setConstant(std::numeric_limits<double>::infinity());
  SafeStop stop2(bare, kH, ss_);
  PlantSettings free;
  free.torque_saturation = false;
  BulletPlant plant2(bare, free);
  plant2.Reset(q, qd0);
  stop2.Step(Mode::kSafe, plant2.q(), plant2.qd());
  ASSERT_TRUE(stop2.tau().allFinite());
  plant2.Step(stop2.tau());
  EXPECT_LE(plant2.qd().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(stop2.phase(), StopPhase::kHolding);
}

TEST_F(SafeStopTest, ReleasedWhileRunningAndReEngagedFromTheNewState) {
  BulletPlant plant(m_, ps_);
  Eigen::VectorXd qd0 = Eigen::VectorXd::Constant(6, 0.5);
  plant.Reset(Pose(), qd0);
  SafeStop stop(m_, kH, ss_);
  for (int k = 0; k < 300; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    plant.Step(stop.tau());
  }
  EXPECT_TRUE(stop.standstill());
  EXPECT_FALSE(stop.Step(Mode::kRunning, plant.q(), plant.qd()));
  EXPECT_EQ(stop.phase(), StopPhase::kOff);
  EXPECT_FALSE(stop.standstill());
  // The controller moves the arm on (here: zero torque for 50 ms, it falls), then dies again.
  for (int k = 0; k < 50; ++k) plant.Step(Eigen::VectorXd::Zero(6));
  const Eigen::VectorXd q1 = plant.q(), qd1 = plant.qd();
  EXPECT_TRUE(stop.Step(Mode::kSafe, q1, qd1));
  EXPECT_EQ(stop.engagements(), 2);
  EXPECT_EQ(stop.engage_position(), q1);
  EXPECT_EQ(stop.engage_velocity(), qd1);
  EXPECT_EQ(stop.phase(), StopPhase::kBraking);
}

TEST_F(SafeStopTest, StandstillIsMonitoredAndTheHoldPositionKept) {
  BulletPlant plant(m_, ps_);
  plant.Reset(Pose(), Eigen::VectorXd::Constant(6, 0.5));
  SafeStop stop(m_, kH, ss_);
  for (int k = 0; k < 500; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    plant.Step(stop.tau());
  }
  ASSERT_TRUE(stop.standstill());
  const Eigen::VectorXd hold = stop.reference_position();
  // A shove: 30 % of joint 2's effort on top of the hold torque for 20 ms.
  bool lost = false;
  for (int k = 0; k < 20; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    Eigen::VectorXd tau = stop.tau();
    tau[1] += 0.3 * m_.tau_max[1];
    plant.Step(tau);
  }
  int64_t back = -1;
  for (int k = 0; k < 2000; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    lost |= !stop.standstill();
    if (lost && stop.standstill() && back < 0) back = k;
    plant.Step(stop.tau());
  }
  EXPECT_TRUE(lost) << "the shove was not seen";
  EXPECT_GE(back, 0) << "standstill not regained within 2 s";
  EXPECT_EQ(stop.reference_position(), hold);  // the same hold position, not a new one
  EXPECT_LE((plant.q() - hold).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(SafeStopTest, ReferenceStaysInsideThePositionLimits) {
  // Joint 3 at 2 rad/s towards q_max, 0.1 rad away: v^2/(2a) = 0.2 rad would pass the limit.
  Eigen::VectorXd q = Pose(), qd0 = Eigen::VectorXd::Zero(6);
  q[2] = m_.q_max[2] - 0.1;
  qd0[2] = 2.0;
  BulletPlant plant(m_, ps_);
  plant.Reset(q, qd0);
  SafeStop stop(m_, kH, ss_);
  for (int k = 0; k < 2000; ++k) {
    stop.Step(Mode::kSafe, plant.q(), plant.qd());
    ASSERT_LE(stop.reference_position()[2], m_.q_max[2]);
    for (int i = 0; i < 6; ++i) ASSERT_LE(std::fabs(stop.tau()[i]), m_.tau_max[i]);
    plant.Step(stop.tau());
  }
  EXPECT_NEAR(plant.q()[2], m_.q_max[2], 5e-3);
  // Engaged past a limit (stops off), it holds there and does not drive the joint back.
  PlantSettings ps;
  ps.position_limits = false;
  BulletPlant past(m_, ps);
  q[2] = m_.q_max[2] + 0.05;
  past.Reset(q, Eigen::VectorXd::Zero(6));
  SafeStop stop2(m_, kH, ss_);
  for (int k = 0; k < 2000; ++k) {
    stop2.Step(Mode::kWaiting, past.q(), past.qd());
    past.Step(stop2.tau());
  }
  EXPECT_NEAR(past.q()[2], q[2], 1e-3);
}

TEST_F(SafeStopTest, Deterministic) {
  Eigen::VectorXd qd0(6);
  qd0 << 1.0, -1.0, 1.0, -2.0, 2.0, -2.0;
  const StopRun a = RunStop(m_, ps_, ss_, Pose(), qd0, 1.0);
  const StopRun b = RunStop(m_, ps_, ss_, Pose(), qd0, 1.0);
  ASSERT_EQ(a.taus.size(), b.taus.size());
  EXPECT_EQ(std::memcmp(a.taus.data(), b.taus.data(), a.taus.size() * sizeof(double)), 0);
}

TEST_F(SafeStopTest, BadSettingsAreRejected) {
  auto bad = [&](auto edit) {
    SafeStopSettings s;
    edit(s);
    EXPECT_THROW(SafeStop(m_, kH, s), std::invalid_argument);
  };
  bad([](SafeStopSettings& s) { s.decel_scale = 0.0; });
  bad([](SafeStopSettings& s) { s.decel_scale = 1.5; });
  bad([](SafeStopSettings& s) { s.kp = -1.0; });
  bad([](SafeStopSettings& s) { s.kd = std::numeric_limits<double>::quiet_NaN(); });
  bad([](SafeStopSettings& s) { s.standstill_velocity = 0.0; });
  bad([](SafeStopSettings& s) { s.standstill_time = -0.1; });
  EXPECT_THROW(SafeStop(m_, 0.0, ss_), std::invalid_argument);
  EXPECT_NO_THROW(SafeStop(m_, kH, ss_));
  EXPECT_STREQ(ToString(StopPhase::kHolding), "holding");
}

}  // namespace
}  // namespace lvi::plant
