// Hard stops of the Bullet plant: every joint, both sides, driven into the stop at speed, with one
// and with several substeps per step.
//
// The bound. Bullet integrates each substep of length h = dt / substeps semi-implicitly: the
// velocity first takes the step's acceleration, v' = v + h a, the joint-limit rows then clip v'
// (an impulse), and the position moves by h v'. A stop row that is not yet active cannot clip, so
// in the substep where the joint crosses the limit it travels at most h (|v| + h |a|) past it;
// once it is past, the row is active and the solver leaves no velocity into the stop (its ERP term
// pulls the joint back), so the overshoot does not grow. Hence, for joint i,
//
//     max_k (q_i,k - q_max,i)  <=  h (v_i + h a_i) + eps,
//
// v_i the largest |qd_i| reached before the stop, a_i the largest |qdd_i| of the arm's own
// dynamics (model::ForwardDynamics, an independent algorithm) over the approach, eps = 1e-6 rad
// for the iterative solver's residual. The bound shrinks with h: substeps > 1 are tested too.
//
// The flag: FLAG_AT_POSITION_LIMIT (plant::StepFlags of the StepInfo) is set, and bit i of
// limit_mask, on every step the joint holds the stop. Release: when the torque reverses, the joint
// leaves the stop (moves away by more than 0.01 rad within 0.3 s) and the bit clears.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "lvi/joint_state_t.hpp"
#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/plant_loop.h"

namespace lvi::plant {
namespace {

struct StopCase {
  int joint;
  int side;  // +1 upper stop, -1 lower stop
  int substeps;
};

std::string Name(const ::testing::TestParamInfo<StopCase>& p) {
  return "joint" + std::to_string(p.param.joint + 1) + (p.param.side > 0 ? "_upper" : "_lower") +
         "_substeps" + std::to_string(p.param.substeps);
}

class HardStopTest : public ::testing::TestWithParam<StopCase> {
 protected:
  HardStopTest() : model_(model::LoadUrdfFile(LVI_DEFAULT_URDF)), data_(model_) {}

  // Gravity compensation plus `push` N*m on joint i.
  Eigen::VectorXd Torque(const Eigen::VectorXd& q, int i, double push) {
    model::ComputeGravity(model_, data_, q);
    Eigen::VectorXd tau = data_.g;
    tau[i] += push;
    return tau;
  }

  model::Model model_;
  model::Data data_;
};

TEST_P(HardStopTest, StopsWithinTheBoundFlagsAndReleases) {
  const StopCase c = GetParam();
  const int i = c.joint, n = model_.nq;
  PlantSettings s;
  s.substeps = c.substeps;
  const double h = s.dt / s.substeps;
  BulletPlant dut(model_, s);
  const double limit = c.side > 0 ? model_.q_max[i] : model_.q_min[i];
  // Mid-range elsewhere (the elbow bent), joint i 0.15 rad before its stop, moving into it at
  // 80 % of its velocity limit.
  Eigen::VectorXd q(n), qd = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) q[j] = 0.5 * (model_.q_min[j] + model_.q_max[j]);
  q[i] = limit - c.side * 0.15;
  qd[i] = c.side * 0.8 * model_.qd_max[i];
  dut.Reset(q, qd);
  const double push = c.side * 0.5 * model_.tau_max[i];

  double v_max = std::abs(qd[i]), a_max = 0.0, overshoot = -1e9;
  int steps_at_stop = 0, flagged_at_stop = 0;
  Eigen::VectorXd qdd(n);
  bool reached = false;
  for (int k = 0; k < 500; ++k) {
    const Eigen::VectorXd tau = Torque(dut.q(), i, push);
    if (!reached) {
      model::ForwardDynamics(model_, data_, dut.q(), dut.qd(), tau.cwiseMax(-model_.tau_max).cwiseMin(model_.tau_max), qdd);
      a_max = std::max(a_max, std::abs(qdd[i]));
      v_max = std::max(v_max, std::abs(dut.qd()[i]));
    }
    const StepInfo info = dut.Step(tau);
    const double past = c.side * (dut.q()[i] - limit);
    overshoot = std::max(overshoot, past);
    if (past > -1e-4) {
      reached = true;
      ++steps_at_stop;
      flagged_at_stop += (info.limit_mask >> i) & 1u;
      EXPECT_NE(StepFlags(info) & lvi::joint_state_t::FLAG_AT_POSITION_LIMIT, 0) << "step " << k;
    }
  }
  ASSERT_TRUE(reached) << "joint " << i + 1 << " never reached its stop";
  const double bound = h * (v_max + h * a_max) + 1e-6;
  EXPECT_LE(overshoot, bound) << "joint " << i + 1 << " went " << overshoot << " rad past its stop (v "
                              << v_max << " rad/s, a " << a_max << " rad/s^2, h " << h << " s)";
  EXPECT_GT(steps_at_stop, 100);
  EXPECT_EQ(flagged_at_stop, steps_at_stop);

  // Reverse the torque: the joint leaves the stop and the bit clears.
  bool released = false;
  for (int k = 0; k < 300 && !released; ++k) {
    const StepInfo info = dut.Step(Torque(dut.q(), i, -push));
    released = c.side * (limit - dut.q()[i]) > 0.01 && ((info.limit_mask >> i) & 1u) == 0;
  }
  EXPECT_TRUE(released) << "joint " << i + 1 << " stuck at its stop after the torque reversed";
}

std::vector<StopCase> AllCases() {
  std::vector<StopCase> v;
  for (int j = 0; j < 6; ++j) {
    for (int side : {+1, -1}) {
      for (int sub : {1, 4}) v.push_back({j, side, sub});
    }
  }
  return v;
}

INSTANTIATE_TEST_SUITE_P(EveryJointBothSides, HardStopTest, ::testing::ValuesIn(AllCases()), Name);

}  // namespace
}  // namespace lvi::plant
