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

}  // namespace
}  // namespace lvi::control
