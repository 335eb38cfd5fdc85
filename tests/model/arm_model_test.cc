// PUMA560 model: reference values of docs/PUMA560.md, finite-difference checks of J and
// Jdot*qd, H against inverse dynamics, SPD-ness, and the power identity along a motion.
#include "model/arm_model.h"

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <gtest/gtest.h>

namespace lvi::model {
namespace {

using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kPi = 3.14159265358979323846;

VectorXd Vec(std::initializer_list<double> v) {
  VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

double Cond2(const MatrixXd& H) {
  Eigen::JacobiSVD<MatrixXd> svd(H);
  const auto& s = svd.singularValues();
  return s[0] / s[s.size() - 1];
}

class PumaTest : public ::testing::Test {
 protected:
  PumaTest() : model_(LoadUrdfFile(LVI_DEFAULT_URDF)), data_(model_) {
    wrist_ = model_.FrameId("wrist_center");
    tool_ = model_.FrameId("tool0");
  }

  VectorXd RandomQ(std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    VectorXd q(model_.nq);
    for (int i = 0; i < model_.nq; ++i) {
      const double lo = std::max(model_.q_min[i], -3.0);
      const double hi = std::min(model_.q_max[i], 3.0);
      q[i] = lo + (hi - lo) * u(rng);
    }
    return q;
  }
  VectorXd RandomQd(std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    VectorXd qd(model_.nq);
    for (int i = 0; i < model_.nq; ++i) qd[i] = u(rng);
    return qd;
  }

  Vector3d Position(int frame, const VectorXd& q) {
    Data d(model_);
    ComputeKinematics(model_, d, frame, q);
    return d.p;
  }

  Model model_;
  Data data_;
  int wrist_ = -1;
  int tool_ = -1;
};

TEST_F(PumaTest, StructureAndArmature) {
  ASSERT_EQ(model_.nq, 6);
  EXPECT_EQ(model_.name, "puma560");
  const VectorXd expected = Vec({0.784030, 2.324815, 0.576873, 0.190791, 0.170706, 0.194065});
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(model_.armature[i], expected[i], 1e-6) << i;
  EXPECT_DOUBLE_EQ(model_.actuators[0].gear_ratio, -62.6111);
  EXPECT_DOUBLE_EQ(model_.actuators[0].rotor_inertia, 200e-6);
  EXPECT_DOUBLE_EQ(model_.actuators[3].viscous, 71.2e-6);
  EXPECT_DOUBLE_EQ(model_.actuators[5].coulomb_pos, 3.96e-3);
  EXPECT_DOUBLE_EQ(model_.actuators[5].coulomb_neg, -10.5e-3);
  EXPECT_DOUBLE_EQ(model_.qdd_max[0], 10.0);
  EXPECT_DOUBLE_EQ(model_.qdd_max[5], 20.0);
  EXPECT_DOUBLE_EQ(model_.qd_max[3], 3.0);
  EXPECT_DOUBLE_EQ(model_.tau_max[1], 186.4);
  EXPECT_NEAR(model_.q_min[1], -kPi / 4, 1e-9);
  EXPECT_NEAR(model_.q_max[1], 5 * kPi / 4, 1e-9);
  // Link 1: no mass, inertia 0.35 about its joint axis only.
  EXPECT_EQ(model_.mass[0], 0.0);
  EXPECT_NEAR(model_.inertia_com[0](2, 2), 0.35, 1e-12);
  EXPECT_NEAR(model_.inertia_com[0](0, 0), 0.0, 1e-12);
  EXPECT_NEAR(model_.inertia_com[0](1, 1), 0.0, 1e-12);
  // Every link is a frame; wrist_center and tool0 ride on body 5.
  EXPECT_EQ(model_.frames[static_cast<size_t>(wrist_)].link, 5);
  EXPECT_EQ(model_.frames[static_cast<size_t>(tool_)].link, 5);
  EXPECT_EQ(model_.frames[static_cast<size_t>(model_.FrameId("base_link"))].link, -1);
  EXPECT_EQ(model_.frames[static_cast<size_t>(model_.FrameId("link3"))].link, 2);
}

TEST_F(PumaTest, ReferenceAtZero) {
  const VectorXd q = VectorXd::Zero(6);
  ComputeAll(model_, data_, wrist_, q, VectorXd::Zero(6));
  EXPECT_TRUE(data_.p.isApprox(Vector3d(0.4521, -0.15005, 1.10363), 1e-9)) << data_.p.transpose();
  const VectorXd dH = Vec({3.961126, 4.456622, 0.938653, 0.192431, 0.171348, 0.194105});
  const VectorXd g = Vec({0, 37.483667, 0.248929, 0, 0, 0});
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(data_.H(i, i), dH[i], 1e-6) << i;
    EXPECT_NEAR(data_.g[i], g[i], 1e-6) << i;
    EXPECT_NEAR(data_.c[i], 0.0, 1e-12) << i;
  }
  EXPECT_NEAR(Cond2(data_.H), 26.548, 5e-4);
}

TEST_F(PumaTest, ReferenceAtSecondPose) {
  const VectorXd q = Vec({0, kPi / 4, -kPi, 0, kPi / 4, 0});
  ComputeAll(model_, data_, wrist_, q, VectorXd::Zero(6));
  EXPECT_NEAR(data_.p.x(), 0.596303, 1e-6);
  EXPECT_NEAR(data_.p.y(), -0.15005, 1e-6);
  EXPECT_NEAR(data_.p.z(), 0.657476, 1e-6);
  const VectorXd g = Vec({0, 31.63988, 6.035138, 0, 0.028253, 0});
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(data_.g[i], g[i], 1e-6) << i;
  EXPECT_NEAR(Cond2(data_.H), 26.913, 5e-4);
}

TEST_F(PumaTest, ReferenceAtGeneralState) {
  const VectorXd q = Vec({0.1, 0.7, -2.2, 0.3, 0.5, -0.4});
  const VectorXd qd = Vec({0.3, -0.2, 0.4, 0.5, -0.6, 0.7});
  ComputeAll(model_, data_, wrist_, q, qd);
  EXPECT_NEAR(data_.p.x(), 0.773584, 1e-6);
  EXPECT_NEAR(data_.p.y(), -0.073186, 1e-6);
  EXPECT_NEAR(data_.p.z(), 0.960298, 1e-6);
  const VectorXd row1 = Vec({4.183639, -0.469311, -0.006269, -0.000963, -0.000991, 0.000021});
  const VectorXd dH = Vec({4.183639, 5.046218, 0.938282, 0.192477, 0.171348, 0.194105});
  const VectorXd g = Vec({0, 36.582383, 8.763469, -0.003993, 0.022669, 0});
  const VectorXd c = Vec({0.097674, 0.095571, -0.007378, -0.000109, -0.000012, 0.000002});
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(data_.H(0, i), row1[i], 1e-6) << i;
    EXPECT_NEAR(data_.H(i, i), dH[i], 1e-6) << i;
    EXPECT_NEAR(data_.g[i], g[i], 1e-6) << i;
    EXPECT_NEAR(data_.c[i], c[i], 1e-6) << i;
  }
  EXPECT_NEAR(data_.H(1, 2), 0.667349, 1e-6);
  const MatrixXd Jref = (MatrixXd(3, 3) << 0.073186, -0.287027, -0.010244,  //
                         0.773584, -0.028799, -0.001028,                     //
                         0, 0.762413, 0.432154)
                            .finished();
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(data_.J(r, col), Jref(r, col), 1e-6) << r << col;
    for (int col = 3; col < 6; ++col) EXPECT_EQ(data_.J(r, col), 0.0) << r << col;
  }
}

TEST_F(PumaTest, ToolFrameUsesWristJoints) {
  const VectorXd q = Vec({0.1, 0.7, -2.2, 0.3, 0.5, -0.4});
  ComputeKinematics(model_, data_, tool_, q);
  for (int col = 3; col < 5; ++col) EXPECT_GT(data_.J.col(col).norm(), 1e-3) << col;
  // Joint 6 turns about the flange z axis, on which tool0 lies: its column vanishes.
  EXPECT_LT(data_.J.col(5).norm(), 1e-12);
  EXPECT_NEAR((data_.p - Position(wrist_, q)).norm(), 0.1, 1e-12);
}

TEST_F(PumaTest, FramePoseAndBaseFrame) {
  const VectorXd q = Vec({0.1, 0.7, -2.2, 0.3, 0.5, -0.4});
  const Eigen::Isometry3d wrist = FramePose(model_, data_, wrist_, q);
  const Eigen::Isometry3d tool = FramePose(model_, data_, tool_, q);
  EXPECT_LT((wrist.translation() - Vector3d(0.773584, -0.073186, 0.960298)).norm(), 1e-6);
  EXPECT_LT((wrist.linear() * wrist.linear().transpose() - Eigen::Matrix3d::Identity()).norm(),
            1e-12);
  EXPECT_LT((tool.translation() - (wrist.translation() + 0.1 * wrist.linear().col(2))).norm(),
            1e-12);
  // The root link rides on the base: fixed position, zero Jacobian and Jdot*qd.
  const int base = model_.FrameId("base_link");
  ComputeAll(model_, data_, base, q, Vec({0.3, -0.2, 0.4, 0.5, -0.6, 0.7}));
  EXPECT_EQ(data_.p, Vector3d::Zero());
  EXPECT_EQ(data_.J, MatrixXd::Zero(3, 6));
  EXPECT_EQ(data_.Jdot_qd, Vector3d::Zero());
}

TEST_F(PumaTest, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(rng);
    for (int frame : {wrist_, tool_, model_.FrameId("link3")}) {
      ComputeKinematics(model_, data_, frame, q);
      const MatrixXd J = data_.J;
      const double h = 1e-6;
      for (int i = 0; i < 6; ++i) {
        VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Vector3d fd = (Position(frame, qp) - Position(frame, qm)) / (2 * h);
        EXPECT_LT((fd - J.col(i)).norm(), 1e-8) << "trial " << trial << " col " << i;
      }
    }
  }
}

TEST_F(PumaTest, JdotQdMatchesFiniteDifferences) {
  std::mt19937 rng(777);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(rng);
    const VectorXd qd = RandomQd(rng);
    for (int frame : {wrist_, tool_}) {
      ComputeAll(model_, data_, frame, q, qd);
      const Vector3d jdqd = data_.Jdot_qd;
      // d/dt (J(q(t)) qd) along q(t) = q + t qd, central difference.
      const double h = 1e-6;
      Data d(model_);
      ComputeKinematics(model_, d, frame, q + h * qd);
      const Vector3d vp = d.J * qd;
      ComputeKinematics(model_, d, frame, q - h * qd);
      const Vector3d vm = d.J * qd;
      EXPECT_LT(((vp - vm) / (2 * h) - jdqd).norm(), 1e-7) << "trial " << trial;
      // Second difference of p gives the same thing.
      const Vector3d p0 = Position(frame, q);
      const double h2 = 1e-4;
      const Vector3d fd2 =
          (Position(frame, q + h2 * qd) - 2 * p0 + Position(frame, q - h2 * qd)) / (h2 * h2);
      EXPECT_LT((fd2 - jdqd).norm(), 1e-5) << "trial " << trial;
    }
  }
}

TEST_F(PumaTest, HSymmetricPositiveDefiniteAndConditioned) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const VectorXd q = RandomQ(rng);
    ComputeMassMatrix(model_, data_, q);
    EXPECT_EQ((data_.H - data_.H.transpose()).norm(), 0.0);
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(data_.H);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.1) << trial;
    const double cond = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
    EXPECT_GT(cond, 15.0);
    EXPECT_LT(cond, 40.0);
  }
}

TEST_F(PumaTest, HAndBiasMatchInverseDynamics) {
  std::mt19937 rng(9);
  VectorXd tau(6);
  for (int trial = 0; trial < 30; ++trial) {
    const VectorXd q = RandomQ(rng);
    const VectorXd qd = RandomQd(rng);
    ComputeAll(model_, data_, wrist_, q, qd);
    const MatrixXd H = data_.H;
    const VectorXd cg = data_.c + data_.g;
    Data d(model_);
    InverseDynamics(model_, d, q, qd, VectorXd::Zero(6), tau);
    EXPECT_LT((tau - cg).norm(), 1e-10);
    InverseDynamics(model_, d, q, VectorXd::Zero(6), VectorXd::Zero(6), tau);
    EXPECT_LT((tau - data_.g).norm(), 1e-10);
    for (int i = 0; i < 6; ++i) {
      InverseDynamics(model_, d, q, VectorXd::Zero(6), VectorXd::Unit(6, i), tau);
      EXPECT_LT((tau - data_.g - H.col(i)).norm(), 1e-10) << "column " << i;
    }
    // A general qdd: superposition.
    const VectorXd qdd = RandomQd(rng);
    InverseDynamics(model_, d, q, qd, qdd, tau);
    EXPECT_LT((tau - (H * qdd + cg)).norm(), 1e-10);
    // The output may alias the acceleration input.
    VectorXd inout = qdd;
    InverseDynamics(model_, d, q, qd, inout, inout);
    EXPECT_EQ(inout, tau);
  }
}

TEST_F(PumaTest, ForwardDynamicsInvertsInverseDynamics) {
  std::mt19937 rng(3);
  VectorXd tau(6), qdd(6);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(rng);
    const VectorXd qd = RandomQd(rng);
    const VectorXd qdd_ref = RandomQd(rng);
    InverseDynamics(model_, data_, q, qd, qdd_ref, tau);
    ForwardDynamics(model_, data_, q, qd, tau, qdd);
    EXPECT_LT((qdd - qdd_ref).norm(), 1e-10);
  }
}

// d/dt (1/2 qd' H qd) = qd' (tau - g) for the frictionless arm (c's work is zero).
TEST_F(PumaTest, PowerIdentityAlongSimulatedMotion) {
  Data d(model_);
  auto tau_of_t = [](double t) {
    VectorXd tau(6);
    for (int i = 0; i < 6; ++i) tau[i] = 2.0 * std::sin(1.3 * t + i) / (1.0 + i);
    return tau;
  };
  auto deriv = [&](double t, const VectorXd& x) {
    VectorXd qdd(6);
    ForwardDynamics(model_, d, x.head(6), x.tail(6), tau_of_t(t), qdd);
    VectorXd dx(12);
    dx << x.tail(6), qdd;
    return dx;
  };
  auto kinetic = [&](const VectorXd& x) {
    ComputeMassMatrix(model_, d, x.head(6));
    return 0.5 * x.tail(6).dot(d.H * x.tail(6));
  };
  auto power = [&](double t, const VectorXd& x) {
    ComputeGravity(model_, d, x.head(6));
    return x.tail(6).dot(tau_of_t(t) - d.g);
  };
  VectorXd x(12);
  x << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4, 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
  const double dt = 1e-3;
  double t = 0.0;
  double work = 0.0;  // integral of qd'(tau - g) dt
  const double e0 = kinetic(x);
  for (int step = 0; step < 1000; ++step) {
    const VectorXd k1 = deriv(t, x);
    const VectorXd k2 = deriv(t + dt / 2, x + dt / 2 * k1);
    const VectorXd k3 = deriv(t + dt / 2, x + dt / 2 * k2);
    const VectorXd k4 = deriv(t + dt, x + dt * k3);
    const VectorXd xn = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    // Simpson's rule; the midpoint state from the RK stages (error O(dt^3)).
    const double p0 = power(t, x);
    const double p1 = power(t + dt, xn);
    const double pm = power(t + dt / 2, x + dt / 4 * (k2 + k3));
    work += dt / 6 * (p0 + 4 * pm + p1);
    x = xn;
    t += dt;
  }
  const double e1 = kinetic(x);
  EXPECT_GT(std::abs(e1 - e0), 1e-2);  // the motion does something
  EXPECT_NEAR(e1 - e0, work, 1e-6 * (1.0 + std::abs(work)));
}

TEST_F(PumaTest, PowerIdentityPointwise) {
  std::mt19937 rng(5);
  Data d(model_);
  VectorXd qdd(6);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(rng);
    const VectorXd qd = RandomQd(rng);
    const VectorXd tau = 5 * RandomQd(rng);
    ForwardDynamics(model_, d, q, qd, tau, qdd);
    const double h = 1e-6;
    ComputeMassMatrix(model_, d, q + h * qd);
    const double ep = 0.5 * (qd + h * qdd).dot(d.H * (qd + h * qdd));
    ComputeMassMatrix(model_, d, q - h * qd);
    const double em = 0.5 * (qd - h * qdd).dot(d.H * (qd - h * qdd));
    ComputeGravity(model_, d, q);
    EXPECT_NEAR((ep - em) / (2 * h), qd.dot(tau - d.g), 1e-6) << trial;
  }
}

TEST_F(PumaTest, Deterministic) {
  const VectorXd q = Vec({0.1, 0.7, -2.2, 0.3, 0.5, -0.4});
  const VectorXd qd = Vec({0.3, -0.2, 0.4, 0.5, -0.6, 0.7});
  ComputeAll(model_, data_, tool_, q, qd);
  Data d2(model_);
  ComputeAll(model_, d2, tool_, q, qd);
  EXPECT_EQ(data_.H, d2.H);
  EXPECT_EQ(data_.c, d2.c);
  EXPECT_EQ(data_.g, d2.g);
  EXPECT_EQ(data_.J, d2.J);
  EXPECT_EQ(data_.p, d2.p);
  EXPECT_EQ(data_.Jdot_qd, d2.Jdot_qd);
}

TEST_F(PumaTest, BadJointVectorsThrow) {
  const VectorXd q7 = VectorXd::Zero(7);
  const VectorXd q6 = VectorXd::Zero(6);
  try {
    ComputeAll(model_, data_, wrist_, q7, q6);
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(), "expected 6 joint positions, got 7");
  }
  try {
    ComputeAll(model_, data_, wrist_, q6, q7);
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(), "expected 6 joint velocities, got 7");
  }
  VectorXd qn = q6;
  qn[2] = std::nan("");
  try {
    ComputeKinematics(model_, data_, wrist_, qn);
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("q[2] is nan"), std::string::npos) << e.what();
  }
  qn[2] = -INFINITY;
  try {
    ComputeGravity(model_, data_, qn);
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("q[2] is -inf"), std::string::npos) << e.what();
  }
  VectorXd tau(6);
  EXPECT_THROW(InverseDynamics(model_, data_, q6, q6, q7, tau), ModelError);
  EXPECT_THROW(ComputeAll(model_, data_, 999, q6, q6), ModelError);
  EXPECT_THROW(ComputeKinematics(model_, data_, -1, q6), ModelError);
  try {
    model_.FrameId("flange");
    FAIL() << "no throw";
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("flange"), std::string::npos);
    EXPECT_NE(msg.find("wrist_center"), std::string::npos);
  }
}

}  // namespace
}  // namespace lvi::model
