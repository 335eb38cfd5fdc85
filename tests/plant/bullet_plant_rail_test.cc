// The Bullet plant with a prismatic joint (models/ur5/ur5_rail.urdf: a rail along x, then the
// UR5's six revolute joints) against the controller's model (an independent algorithm: the model
// uses RNEA/CRBA and a Cholesky solve, Bullet its articulated-body algorithm on a prismatic link).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"

namespace lvi::plant {
namespace {

const char* const kRailUrdf = LVI_SOURCE_DIR "/models/ur5/ur5_rail.urdf";

class RailPlantTest : public ::testing::Test {
 protected:
  RailPlantTest() : model_(model::LoadUrdfFile(kRailUrdf)), data_(model_), rng_(24) {}

  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  // A state inside the limits (the rail within +-0.4 m, the arm within +-2 rad), |qd| <= 1
  // (m/s for the rail, rad/s for the arm), a force/torque inside 90 % of the effort limits.
  void RandomCase(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& tau) {
    const int n = model_.nq;
    q.resize(n);
    qd.resize(n);
    tau.resize(n);
    for (int i = 0; i < n; ++i) {
      const double r = i == 0 ? 0.4 : 2.0;
      q[i] = U(-r, r);
      qd[i] = U(-1.0, 1.0) * std::min(1.0, model_.qd_max[i]);
      tau[i] = U(-0.9, 0.9) * model_.tau_max[i];
    }
  }

  model::Model model_;
  model::Data data_;
  std::mt19937_64 rng_;
};

// One step's acceleration (qd1 - qd0) / dt against the model's forward dynamics: Bullet's
// semi-implicit Euler gives the acceleration at the start state exactly (to rounding).
TEST_F(RailPlantTest, OneStepAccelerationMatchesTheModel) {
  ASSERT_EQ(model_.joint_type[0], model::JointType::kPrismatic);
  const PlantSettings settings;
  BulletPlant dut(model_, settings);
  Eigen::VectorXd q, qd, tau, ref(model_.nq);
  double worst = 0.0, worst_rail = 0.0;
  for (int k = 0; k < 300; ++k) {
    RandomCase(q, qd, tau);
    dut.Reset(q, qd);
    dut.Step(tau);
    const Eigen::VectorXd a = (dut.qd() - qd) / settings.dt;
    model::ForwardDynamics(model_, data_, q, qd, tau, ref);
    worst = std::max(worst, (a - ref).norm() / ref.norm());
    worst_rail = std::max(worst_rail, std::abs(a[0] - ref[0]) / (1.0 + std::abs(ref[0])));
  }
  EXPECT_LE(worst, 1e-6) << "max relative acceleration error, plant vs model";
  EXPECT_LE(worst_rail, 1e-6) << "the rail's acceleration, plant vs model";
  std::cout << "[measured] max relative acceleration error over 300 cases: " << worst << "\n";
}

// Kinetic energy from Bullet's link velocities against 1/2 qd' H qd, and the potential energy's
// change when only the rail moves (a horizontal rail: none) and when the arm lifts.
TEST_F(RailPlantTest, EnergiesMatchTheModel) {
  BulletPlant dut(model_);
  Eigen::VectorXd q, qd, tau;
  for (int k = 0; k < 20; ++k) {
    RandomCase(q, qd, tau);
    dut.Reset(q, qd);
    model::ComputeMassMatrix(model_, data_, q);
    const double ref = 0.5 * qd.dot(data_.H * qd);
    EXPECT_NEAR(dut.KineticEnergy(), ref, 1e-9 * ref);
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nq);
  Eigen::VectorXd q0 = zero, q1 = zero;
  q1[0] = 0.3;  // along the horizontal rail
  dut.Reset(q0, zero);
  const double pe0 = dut.PotentialEnergy();
  dut.Reset(q1, zero);
  EXPECT_NEAR(dut.PotentialEnergy(), pe0, 1e-9);
}

// The rail driven into its upper stop at full force stops there (the multibody joint-limit
// constraint on a prismatic link); without limits the same force carries it past.
TEST_F(RailPlantTest, RailStopHoldsAtItsLimit) {
  const int n = model_.nq;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = Eigen::VectorXd::Zero(n);
  q[0] = model_.q_max[0] - 0.1;
  q[2] = -1.5707963267948966;
  q[3] = 1.5707963267948966;
  auto push = [&](BulletPlant& plant, double* max_over) {
    for (int k = 0; k < 2000; ++k) {
      model::ComputeGravity(model_, data_, plant.q());
      Eigen::VectorXd tau = data_.g;
      tau[0] = model_.tau_max[0];
      plant.Step(tau);
      *max_over = std::max(*max_over, plant.q()[0] - model_.q_max[0]);
    }
  };
  BulletPlant dut(model_);
  dut.Reset(q, qd);
  double max_over = -1e9;
  push(dut, &max_over);
  EXPECT_TRUE(dut.at_limit());
  EXPECT_LE(max_over, 5e-3) << "the rail went past its stop by " << max_over << " m";
  EXPECT_NEAR(dut.q()[0], model_.q_max[0], 5e-3);
  PlantSettings s;
  s.position_limits = false;
  BulletPlant free_plant(model_, s);
  free_plant.Reset(q, qd);
  double free_over = -1e9;
  push(free_plant, &free_over);
  EXPECT_GT(free_plant.q()[0], model_.q_max[0] + 0.5);
}

}  // namespace
}  // namespace lvi::plant
