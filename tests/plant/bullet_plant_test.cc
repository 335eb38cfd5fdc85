// Physics tests of the Bullet plant against the controller's model (an independent algorithm:
// the model uses RNEA/CRBA and a Cholesky solve, Bullet its articulated-body algorithm).
#include "plant/bullet_plant.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "model/arm_model.h"

namespace lvi::plant {
namespace {

class BulletPlantTest : public ::testing::Test {
 protected:
  BulletPlantTest() : model_(model::LoadUrdfFile(LVI_DEFAULT_URDF)), data_(model_), rng_(20261214) {}

  // Uniform in [lo, hi].
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  // A random state strictly inside the limits (margin 0.1 rad), |qd| <= 1.5 rad/s, and a torque
  // inside 90 % of the effort limits.
  void RandomCase(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& tau) {
    const int n = model_.nq;
    q.resize(n);
    qd.resize(n);
    tau.resize(n);
    for (int i = 0; i < n; ++i) {
      q[i] = U(model_.q_min[i] + 0.1, model_.q_max[i] - 0.1);
      qd[i] = U(-1.5, 1.5);
      tau[i] = U(-0.9, 0.9) * model_.tau_max[i];
    }
  }

  // Largest relative error over `cases` random one-step accelerations, plant vs model.
  double MaxRelativeAccelError(const PlantSettings& settings, int cases) {
    BulletPlant dut(model_, settings);
    Eigen::VectorXd q, qd, tau, ref(model_.nq);
    double worst = 0.0;
    for (int k = 0; k < cases; ++k) {
      RandomCase(q, qd, tau);
      dut.Reset(q, qd);
      dut.Step(tau);
      const Eigen::VectorXd a = (dut.qd() - qd) / settings.dt;  // acceleration over the step
      model::ForwardDynamics(model_, data_, q, qd, tau, ref);
      worst = std::max(worst, (a - ref).norm() / ref.norm());
    }
    return worst;
  }

  model::Model model_;
  model::Data data_;
  std::mt19937_64 rng_;
};

TEST_F(BulletPlantTest, OneStepAccelerationMatchesModelWithRotorInertia) {
  const double err = MaxRelativeAccelError(PlantSettings(), 500);
  EXPECT_LE(err, 1e-6) << "max relative error of (qd1 - qd0)/dt vs (H + Ia)^-1 (tau - c - g): "
                       << err;
  std::cout << "[measured] max relative acceleration error over 500 random cases: " << err << "\n";
}

// Substeps converge to the true motion: the plant's state after T = 50 ms of constant torque,
// against an independent reference (the controller's model, RNEA/CRBA forward dynamics,
// integrated with classical RK4 at h = 10 us, whose own error is ~h^4 and negligible here).
// Bullet integrates with semi-implicit Euler, a first-order method: the error must fall
// monotonically as the substeps grow, by a factor near 2 per doubling (observed order in
// [0.7, 1.3]; a method-independent bound would be "order >= 0.7"), and with 8 substeps it must
// be a small fraction of the distance travelled.
TEST_F(BulletPlantTest, SubstepsConvergeToTheModelsMotionAtFirstOrder) {
  constexpr double kT = 0.05;
  const int n = model_.nq;
  auto rk4 = [&](Eigen::VectorXd q, Eigen::VectorXd qd, const Eigen::VectorXd& tau) {
    const double h = 1e-5;
    Eigen::VectorXd k1v(n), k2v(n), k3v(n), k4v(n);
    for (int k = 0; k < static_cast<int>(kT / h + 0.5); ++k) {
      model::ForwardDynamics(model_, data_, q, qd, tau, k1v);
      const Eigen::VectorXd k1q = qd;
      model::ForwardDynamics(model_, data_, q + 0.5 * h * k1q, qd + 0.5 * h * k1v, tau, k2v);
      const Eigen::VectorXd k2q = qd + 0.5 * h * k1v;
      model::ForwardDynamics(model_, data_, q + 0.5 * h * k2q, qd + 0.5 * h * k2v, tau, k3v);
      const Eigen::VectorXd k3q = qd + 0.5 * h * k2v;
      model::ForwardDynamics(model_, data_, q + h * k3q, qd + h * k3v, tau, k4v);
      const Eigen::VectorXd k4q = qd + h * k3v;
      q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
      qd += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    return std::make_pair(q, qd);
  };
  int cases = 0;
  for (int c = 0; c < 6 && cases < 3; ++c) {
    Eigen::VectorXd q, qd, tau;
    RandomCase(q, qd, tau);
    tau *= 0.3;
    const auto [q_ref, qd_ref] = rk4(q, qd, tau);
    const double travelled = (q_ref - q).norm();
    std::vector<double> err;
    bool at_stop = false;
    for (int sub : {1, 2, 4, 8}) {
      PlantSettings s;
      s.substeps = sub;
      BulletPlant dut(model_, s);
      dut.Reset(q, qd);
      for (int k = 0; k < static_cast<int>(kT / s.dt + 0.5); ++k) at_stop = dut.Step(tau).at_position_limit || at_stop;
      EXPECT_NEAR(dut.time(), kT, 1e-12);
      err.push_back(std::max((dut.q() - q_ref).norm(), 1e-3 * (dut.qd() - qd_ref).norm()));
    }
    if (at_stop) continue;  // a hard stop is not in the model's dynamics: not this test's case
    ++cases;
    std::cout << "[measured] case " << c << ": travelled " << travelled << " rad, error substeps 1/2/4/8 = "
              << err[0] << " / " << err[1] << " / " << err[2] << " / " << err[3] << "\n";
    for (size_t i = 0; i + 1 < err.size(); ++i) {
      EXPECT_LT(err[i + 1], err[i]) << "case " << c << ": no convergence at doubling " << i;
      const double order = std::log2(err[i] / err[i + 1]);
      EXPECT_GE(order, 0.7) << "case " << c << " doubling " << i;
      EXPECT_LE(order, 1.3) << "case " << c << " doubling " << i;
    }
    EXPECT_LT(err[3], 1e-2 * travelled) << "case " << c;
  }
  EXPECT_EQ(cases, 3) << "too many random cases reached a hard stop";
}

TEST_F(BulletPlantTest, DroppingRotorInertiaBreaksAgreement) {
  // The accuracy check above is sensitive to the rotor inertia: without it the error is large.
  PlantSettings s;
  s.rotor_inertia = false;
  const double err = MaxRelativeAccelError(s, 50);
  EXPECT_GT(err, 1e-2) << "links-only Bullet should disagree with (H + Ia), got " << err;
}

TEST_F(BulletPlantTest, AccelerationHelperMatchesStep) {
  BulletPlant dut(model_);
  Eigen::VectorXd q, qd, tau, a(model_.nq);
  RandomCase(q, qd, tau);
  dut.Acceleration(q, qd, tau, a);
  dut.Reset(q, qd);
  dut.Step(tau);
  EXPECT_LE((a - dut.qdd()).norm(), 1e-9 * a.norm());
}

TEST_F(BulletPlantTest, KineticEnergyMatchesModelInertia) {
  BulletPlant dut(model_);
  Eigen::VectorXd q, qd, tau;
  for (int k = 0; k < 20; ++k) {
    RandomCase(q, qd, tau);
    dut.Reset(q, qd);
    model::ComputeMassMatrix(model_, data_, q);
    const double ref = 0.5 * qd.dot(data_.H * qd);
    EXPECT_NEAR(dut.KineticEnergy(), ref, 1e-9 * ref);
  }
}

// Largest |E(t) - E(0)| over 10 s of free swing (zero torque, no friction, no limits) from an
// outstretched pose, with the plant's semi-implicit Euler at dt / substeps.
struct Drift {
  double e0, max_abs, ke_max, pe_range;
};
Drift FreeSwingDrift(const model::Model& model, int substeps) {
  PlantSettings s;
  s.position_limits = false;
  s.torque_saturation = false;
  s.substeps = substeps;
  BulletPlant dut(model, s);
  Eigen::VectorXd q0(6), qd0(6);
  q0 << 0.3, 0.2, -1.2, 0.5, 0.8, 0.1;
  qd0 << 0.5, -0.3, 0.4, 1.0, -0.8, 1.2;
  dut.Reset(q0, qd0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  Drift d{dut.KineticEnergy() + dut.PotentialEnergy(), 0.0, dut.KineticEnergy(), 0.0};
  double pe_min = dut.PotentialEnergy(), pe_max = pe_min;
  const int steps = static_cast<int>(std::lround(10.0 / s.dt));
  for (int k = 0; k < steps; ++k) {
    dut.Step(zero);
    const double e = dut.KineticEnergy() + dut.PotentialEnergy();
    d.max_abs = std::max(d.max_abs, std::abs(e - d.e0));
    d.ke_max = std::max(d.ke_max, dut.KineticEnergy());
    pe_min = std::min(pe_min, dut.PotentialEnergy());
    pe_max = std::max(pe_max, dut.PotentialEnergy());
  }
  d.pe_range = pe_max - pe_min;
  return d;
}

TEST_F(BulletPlantTest, EnergyDriftOfFreeSwing) {
  // Semi-implicit Euler drifts O(h): at the default 1 ms (1 substep) the drift is about 1e-3 of
  // E0; 16 substeps (h = 62.5 us) bring it under 1e-4. Both are measured; the bound is asserted
  // for the 16-substep configuration, and the 1-substep number is bounded at 2e-3 so that a
  // regression there shows too. E includes 1/2 qd' diag(Ia) qd; potential is zero at the base.
  const Drift d1 = FreeSwingDrift(model_, 1);
  const Drift d16 = FreeSwingDrift(model_, 16);
  const double rel1 = d1.max_abs / std::abs(d1.e0), rel16 = d16.max_abs / std::abs(d16.e0);
  std::cout << "[measured] free swing 10 s: E0 = " << d1.e0 << " J, potential range "
            << d1.pe_range << " J, max kinetic " << d1.ke_max << " J\n"
            << "[measured]   1 substep  (h = 1 ms):    max |E - E0| = " << d1.max_abs
            << " J, relative " << rel1 << "\n"
            << "[measured]   16 substeps (h = 62.5 us): max |E - E0| = " << d16.max_abs
            << " J, relative " << rel16 << "\n";
  EXPECT_GT(d1.pe_range, 1.0) << "the arm should really swing";
  EXPECT_LE(rel16, 1e-4) << "16 substeps: max |E - E0| / |E0| = " << rel16 << " ("
                         << d16.max_abs << " J of " << d16.e0 << " J)";
  EXPECT_LE(rel1, 2e-3) << "1 substep: max |E - E0| / |E0| = " << rel1;
}

TEST_F(BulletPlantTest, MatchesPublishedPuma560ReferenceValues) {
  // Independent of the controller model's code: H, g, c recovered from the plant's own
  // accelerations, checked against docs/PUMA560.md (6 published decimals).
  PlantSettings s;
  s.position_limits = false;
  s.torque_saturation = false;
  BulletPlant dut(model_, s);
  auto recover = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::MatrixXd& h,
                     Eigen::VectorXd& g, Eigen::VectorXd& c) {
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
    Eigen::VectorXd a0(6), a(6);
    dut.Acceleration(q, zero, zero, a0);  // = -H^-1 g
    Eigen::MatrixXd hinv(6, 6);
    for (int k = 0; k < 6; ++k) {
      dut.Acceleration(q, zero, Eigen::VectorXd::Unit(6, k), a);
      hinv.col(k) = a - a0;
    }
    h = hinv.inverse();
    g = -h * a0;
    dut.Acceleration(q, qd, zero, a);
    c = -h * a - g;
  };
  Eigen::MatrixXd h;
  Eigen::VectorXd g, c;
  constexpr double kTol = 2e-6;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd = Eigen::VectorXd::Zero(6);
  recover(q, qd, h, g, c);
  Eigen::VectorXd diag_ref(6), g_ref(6);
  diag_ref << 3.961126, 4.456622, 0.938653, 0.192431, 0.171348, 0.194105;
  g_ref << 0, 37.483667, 0.248929, 0, 0, 0;
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(h(i, i), diag_ref[i], kTol) << "diag H at q = 0, joint " << i;
    EXPECT_NEAR(g[i], g_ref[i], kTol) << "g at q = 0, joint " << i;
  }
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  qd << 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
  recover(q, qd, h, g, c);
  Eigen::VectorXd row1(6), c_ref(6);
  row1 << 4.183639, -0.469311, -0.006269, -0.000963, -0.000991, 0.000021;
  diag_ref << 4.183639, 5.046218, 0.938282, 0.192477, 0.171348, 0.194105;
  g_ref << 0, 36.582383, 8.763469, -0.003993, 0.022669, 0;
  c_ref << 0.097674, 0.095571, -0.007378, -0.000109, -0.000012, 0.000002;
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(h(0, i), row1[i], kTol) << "H row 1, column " << i;
    EXPECT_NEAR(h(i, i), diag_ref[i], kTol) << "diag H, joint " << i;
    EXPECT_NEAR(g[i], g_ref[i], kTol) << "g, joint " << i;
    EXPECT_NEAR(c[i], c_ref[i], kTol) << "c, joint " << i;
  }
  EXPECT_NEAR(h(1, 2), 0.667349, kTol);
}

TEST_F(BulletPlantTest, TorqueIsSaturatedAtEffortLimits) {
  BulletPlant dut(model_);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd = Eigen::VectorXd::Zero(6);
  q[1] = 0.5;
  dut.Reset(q, qd);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(6);
  tau[1] = 10.0 * model_.tau_max[1];
  tau[4] = -3.0 * model_.tau_max[4];
  const StepInfo info = dut.Step(tau);
  EXPECT_TRUE(info.torque_saturated);
  EXPECT_EQ(info.saturated_mask, (1u << 1) | (1u << 4));
  EXPECT_DOUBLE_EQ(dut.applied_tau()[1], model_.tau_max[1]);
  EXPECT_DOUBLE_EQ(dut.applied_tau()[4], -model_.tau_max[4]);
  EXPECT_DOUBLE_EQ(dut.applied_tau()[0], 0.0);
  // The motion is the saturated torque's motion.
  Eigen::VectorXd ref(6);
  model::ForwardDynamics(model_, data_, q, qd, dut.applied_tau(), ref);
  EXPECT_LE((dut.qdd() - ref).norm(), 1e-6 * ref.norm());
}

TEST_F(BulletPlantTest, HardStopHoldsJointAtLimit) {
  // Drive joint 3 (index 2) into its upper stop at full effort; it must stop there.
  BulletPlant dut(model_);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd = Eigen::VectorXd::Zero(6);
  q[1] = 0.5;
  q[2] = model_.q_max[2] - 0.2;
  dut.Reset(q, qd);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(6);
  model::ComputeGravity(model_, data_, q);
  tau = data_.g;
  tau[2] = model_.tau_max[2];
  double max_over = -1e9;
  bool flagged = false;
  for (int k = 0; k < 2000; ++k) {
    model::ComputeGravity(model_, data_, dut.q());
    tau = data_.g;
    tau[2] = model_.tau_max[2];
    const StepInfo info = dut.Step(tau);
    max_over = std::max(max_over, dut.q()[2] - model_.q_max[2]);
    flagged = flagged || (info.limit_mask & (1u << 2)) != 0;
  }
  EXPECT_TRUE(flagged);
  EXPECT_TRUE(dut.at_limit());
  EXPECT_LE(max_over, 5e-3) << "joint 3 went past its stop by " << max_over << " rad";
  EXPECT_NEAR(dut.q()[2], model_.q_max[2], 5e-3);
  EXPECT_NEAR(dut.qd()[2], 0.0, 1e-2);
  // Without limits the same torque carries it far past.
  PlantSettings s;
  s.position_limits = false;
  BulletPlant free_plant(model_, s);
  free_plant.Reset(q, qd);
  for (int k = 0; k < 2000; ++k) {
    model::ComputeGravity(model_, data_, free_plant.q());
    tau = data_.g;
    tau[2] = model_.tau_max[2];
    free_plant.Step(tau);
  }
  EXPECT_GT(free_plant.q()[2], model_.q_max[2] + 0.5);
}

TEST_F(BulletPlantTest, SameInputsGiveBitIdenticalOutputs) {
  BulletPlant a(model_), b(model_);
  Eigen::VectorXd q, qd, tau;
  RandomCase(q, qd, tau);
  a.Reset(q, qd);
  b.Reset(q, qd);
  for (int k = 0; k < 500; ++k) {
    a.Step(tau);
    b.Step(tau);
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(a.q()[i], b.q()[i]);
    EXPECT_EQ(a.qd()[i], b.qd()[i]);
  }
}

TEST_F(BulletPlantTest, FrictionIsOffByDefaultAndDissipatesWhenOn) {
  EXPECT_FALSE(PlantSettings().friction);
  PlantSettings s;
  s.friction = true;
  s.gravity = false;
  s.position_limits = false;
  BulletPlant dut(model_, s);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd = Eigen::VectorXd::Zero(6);
  qd[0] = 1.0;
  dut.Reset(q, qd);
  const double e0 = dut.KineticEnergy();
  for (int k = 0; k < 200; ++k) dut.Step(Eigen::VectorXd::Zero(6));
  EXPECT_LT(dut.KineticEnergy(), 0.9 * e0);
  // Joint-side viscous B G^2 plus Coulomb |G| Tc at qd > 0: deceleration at the start.
  const auto& a = model_.actuators[0];
  const double expected_torque = -(a.viscous * a.gear_ratio * a.gear_ratio * 1.0) -
                                 std::abs(a.gear_ratio) * (a.gear_ratio < 0 ? -a.coulomb_neg
                                                                             : a.coulomb_pos);
  BulletPlant one(model_, s);
  one.Reset(q, qd);
  one.Step(Eigen::VectorXd::Zero(6));
  EXPECT_NEAR(one.link_tau()[0] + one.armature()[0] * one.qdd()[0], expected_torque,
              1e-9 * std::abs(expected_torque));
}

TEST_F(BulletPlantTest, BadInputThrowsWithMessage) {
  BulletPlant dut(model_);
  try {
    dut.Step(Eigen::VectorXd::Zero(7));
    FAIL() << "no throw";
  } catch (const PlantError& e) {
    EXPECT_STREQ(e.what(), "expected 6 joint torques, got 7");
  }
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(6);
  tau[2] = std::nan("");
  try {
    dut.Step(tau);
    FAIL() << "no throw";
  } catch (const PlantError& e) {
    EXPECT_STREQ(e.what(), "tau[2] is nan");
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[1] = -2.0;
  EXPECT_THROW(dut.Reset(q, Eigen::VectorXd::Zero(6)), PlantError);
  EXPECT_THROW(dut.Reset(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(5)), PlantError);
  PlantSettings bad;
  bad.substeps = 0;
  EXPECT_THROW(BulletPlant(model_, bad), PlantError);
  bad = PlantSettings();
  bad.dt = -1.0;
  EXPECT_THROW(BulletPlant(model_, bad), PlantError);
}

TEST_F(BulletPlantTest, StartsInsideLimitsAtRest) {
  BulletPlant dut(model_);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(dut.q()[i], model_.q_min[i]);
    EXPECT_LE(dut.q()[i], model_.q_max[i]);
    EXPECT_EQ(dut.qd()[i], 0.0);
  }
  EXPECT_EQ(dut.time(), 0.0);
  dut.Step(Eigen::VectorXd::Zero(6));
  EXPECT_EQ(dut.step_count(), 1);
  EXPECT_DOUBLE_EQ(dut.time(), 1e-3);
}

}  // namespace
}  // namespace lvi::plant
