// LineTask: the rest-to-rest profile s(t) = L (t/T - sin(2 pi t/T)/(2 pi)).
#include "controller/control/task.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lvi::control {
namespace {

class LineTaskTest : public ::testing::Test {
 protected:
  const Eigen::Vector3d start_{0.717161, -0.15005, 0.845792};
  const Eigen::Vector3d delta_{-0.8, 0.8, 0.0};
  LineTask dut_{start_, delta_, 10.0};
};

TEST_F(LineTaskTest, LengthIsPointEightRootTwo) {
  EXPECT_NEAR(dut_.length(), 0.8 * std::sqrt(2.0), 1e-15);
  EXPECT_DOUBLE_EQ(dut_.duration(), 10.0);
  EXPECT_TRUE(dut_.end().isApprox(start_ + delta_));
}

TEST_F(LineTaskTest, RestToRest) {
  for (double t : {-1.0, 0.0}) {
    const TaskReference r = dut_.At(t);
    EXPECT_EQ(r.r, start_) << t;
    EXPECT_EQ(r.rd.norm(), 0.0) << t;
    EXPECT_EQ(r.rdd.norm(), 0.0) << t;
  }
  for (double t : {10.0, 10.5, 1e9}) {
    const TaskReference r = dut_.At(t);
    EXPECT_EQ(r.r, Eigen::Vector3d(start_ + delta_)) << t;
    EXPECT_EQ(r.rd.norm(), 0.0) << t;
    EXPECT_EQ(r.rdd.norm(), 0.0) << t;
  }
  // Continuous at the ends: just inside, speed and acceleration are small.
  EXPECT_LT(dut_.At(1e-6).rd.norm(), 1e-9);
  EXPECT_LT(dut_.At(10.0 - 1e-6).rd.norm(), 1e-9);
  EXPECT_NEAR((dut_.At(10.0 - 1e-9).r - dut_.end()).norm(), 0.0, 1e-12);
}

TEST_F(LineTaskTest, PeakSpeedAtMidpoint) {
  const TaskReference mid = dut_.At(5.0);
  EXPECT_NEAR(mid.rd.norm(), 2.0 * dut_.length() / 10.0, 1e-12);  // 0.226 m/s
  EXPECT_NEAR(mid.rdd.norm(), 0.0, 1e-12);
  EXPECT_NEAR((mid.r - start_).norm(), dut_.length() / 2.0, 1e-12);
}

TEST_F(LineTaskTest, DerivativesMatchFiniteDifferences) {
  const double h = 1e-5;
  for (double t = 0.05; t < 10.0; t += 0.37) {
    const TaskReference r = dut_.At(t);
    const TaskReference rp = dut_.At(t + h), rm = dut_.At(t - h);
    const Eigen::Vector3d rd_fd = (rp.r - rm.r) / (2 * h);
    const Eigen::Vector3d rdd_fd = (rp.rd - rm.rd) / (2 * h);
    EXPECT_LT((rd_fd - r.rd).norm(), 1e-8) << "t=" << t;
    EXPECT_LT((rdd_fd - r.rdd).norm(), 1e-8) << "t=" << t;
  }
}

TEST_F(LineTaskTest, StaysOnTheLine) {
  const Eigen::Vector3d u = delta_.normalized();
  for (double t = 0.0; t <= 10.0; t += 0.5) {
    const Eigen::Vector3d e = dut_.At(t).r - start_;
    EXPECT_LT((e - u * u.dot(e)).norm(), 1e-15);
    EXPECT_GE(u.dot(e), -1e-15);
  }
}

TEST(LineTaskErrors, RejectsBadArguments) {
  EXPECT_THROW(LineTask(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 0.0), std::invalid_argument);
  EXPECT_THROW(LineTask(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), -1.0), std::invalid_argument);
  EXPECT_THROW(LineTask(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), NAN), std::invalid_argument);
  EXPECT_THROW(LineTask(Eigen::Vector3d::Constant(NAN), Eigen::Vector3d::Ones(), 1.0), std::invalid_argument);
  try {
    LineTask(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), -1.0);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("got -1"), std::string::npos) << e.what();
  }
  // Zero length is allowed: a hold at the start.
  const LineTask still(Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero(), 1.0);
  EXPECT_EQ(still.At(0.5).r, Eigen::Vector3d::Ones());
  EXPECT_EQ(still.At(NAN).r, Eigen::Vector3d::Ones());
}

}  // namespace
}  // namespace lvi::control
