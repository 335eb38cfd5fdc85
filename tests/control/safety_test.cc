#include "controller/control/safety.h"

#include <cmath>

#include <gtest/gtest.h>

namespace lvi::control {
namespace {

TEST(Safety, ClampTorque) {
  Eigen::VectorXd lim(4), tau(4);
  lim << 1.0, 2.0, 3.0, 4.0;
  tau << 0.5, -2.5, 3.0, NAN;
  EXPECT_EQ(ClampTorque(lim, tau), 2);
  EXPECT_EQ(tau[0], 0.5);
  EXPECT_EQ(tau[1], -2.0);
  EXPECT_EQ(tau[2], 3.0);
  EXPECT_EQ(tau[3], 0.0);
  tau << INFINITY, -INFINITY, 0.0, 0.0;
  EXPECT_EQ(ClampTorque(lim, tau), 2);
  EXPECT_EQ(tau[0], 1.0);
  EXPECT_EQ(tau[1], -2.0);
}

TEST(Safety, FiniteChecks) {
  Eigen::VectorXd v = Eigen::VectorXd::Ones(3);
  EXPECT_TRUE(AllFinite(v));
  v[1] = NAN;
  EXPECT_FALSE(AllFinite(v));
  v[2] = -INFINITY;
  EXPECT_EQ(ZeroNonFinite(v), 2);
  EXPECT_TRUE(AllFinite(v));
  EXPECT_EQ(v[1], 0.0);
}

TEST(Safety, BrakingAccelerationSaturatesAtTheFractionOfTheLimit) {
  Eigen::VectorXd qd(5), amax(5), qdd(5);
  qd << 0.5, -2.0, 2.0, NAN, 0.1;
  amax << 10.0, 10.0, 10.0, 10.0, INFINITY;
  EXPECT_EQ(BrakingAcceleration(qd, amax, 10.0, 0.9, qdd), 2);
  EXPECT_EQ(qdd[0], -5.0);  // -kd qd, inside the limit: unchanged law
  EXPECT_EQ(qdd[1], 9.0);   // 20 rad/s^2 asked, 0.9 * 10 given
  EXPECT_EQ(qdd[2], -9.0);
  EXPECT_EQ(qdd[3], 0.0);   // no finite velocity, no braking
  EXPECT_EQ(qdd[4], -1.0);  // no limit: -kd qd
}

TEST(Safety, GuardVelocityLimitLandsOnTheLimitAndNoFurther) {
  const double dt = 0.001;
  Eigen::VectorXd qd(4), vmax(4), amax(4), qdd(4);
  vmax << 2.0, 2.0, 2.0, 2.0;
  amax << 10.0, 10.0, 10.0, 10.0;
  qd << 1.9995, -1.9995, 0.0, 2.1;
  qdd << 1.0, -1.0, 5.0, 0.0;
  EXPECT_EQ(GuardVelocityLimit(qd, vmax, amax, dt, 0.0, qdd), 3);
  EXPECT_NEAR(qd[0] + dt * qdd[0], 2.0, 1e-12);   // lowered to land on +qd_max
  EXPECT_NEAR(qd[1] + dt * qdd[1], -2.0, 1e-12);
  EXPECT_EQ(qdd[2], 5.0);                         // far from the limit: untouched, bit for bit
  EXPECT_EQ(qdd[3], -10.0);                       // already past: brake, but within qdd_max
  // Margin: lands on (1 - margin) qd_max.
  qd << 1.9, 0.0, 0.0, 0.0;
  qdd << 200.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(GuardVelocityLimit(qd, vmax, amax, dt, 0.01, qdd), 1);
  EXPECT_NEAR(qd[0] + dt * qdd[0], 1.98, 1e-12);
}

}  // namespace
}  // namespace lvi::control
