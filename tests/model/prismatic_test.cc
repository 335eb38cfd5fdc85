// Prismatic joints as real joints of the model: the UR5 on a rail (models/ur5/ur5_rail.urdf)
// and random chains that mix prismatic and revolute joints (tilted axes, rpy placements, full
// inertia tensors), each against oracles written here from the URDF text alone (read with
// tinyxml2): an independent forward kinematics of every link, J_pose and J_pose' q' by finite
// differences of it, H from the kinetic energy (sum m J_c'J_c + J_w' I J_w with finite-difference
// Jacobians of the independent kinematics), g from the potential energy, c from the Christoffel
// symbols of H (q'c = 1/2 q'H'q' and Lagrange), and the energy balance along a motion.
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include "model/arm_model.h"
#include "tests/model/ref_urdf.h"

namespace lvi::model {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

const char* const kRailUrdf = LVI_SOURCE_DIR "/models/ur5/ur5_rail.urdf";

using ref::Origin;
using ref::Triple;

// The URDF as this test reads it: links with inertials, joints by parent; the moving joints
// numbered in the order the walk from the root meets them (a serial chain).
class RefChain {
 public:
  explicit RefChain(const std::string& xml) {
    EXPECT_EQ(doc_.Parse(xml.c_str()), tinyxml2::XML_SUCCESS);
    const tinyxml2::XMLElement* robot = doc_.FirstChildElement("robot");
    std::map<std::string, bool> is_child;
    for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      Link link;
      if (auto* in = l->FirstChildElement("inertial")) {
        link.mass = in->FirstChildElement("mass")->DoubleAttribute("value");
        link.com = Origin(in);
        auto* I = in->FirstChildElement("inertia");
        const double xx = I->DoubleAttribute("ixx"), xy = I->DoubleAttribute("ixy"),
                     xz = I->DoubleAttribute("ixz"), yy = I->DoubleAttribute("iyy"),
                     yz = I->DoubleAttribute("iyz"), zz = I->DoubleAttribute("izz");
        link.inertia << xx, xy, xz, xy, yy, yz, xz, yz, zz;
      }
      links_[l->Attribute("name")] = link;
    }
    for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      Joint joint;
      joint.type = j->Attribute("type");
      joint.child = j->FirstChildElement("child")->Attribute("link");
      joint.origin = Origin(j);
      auto* ax = j->FirstChildElement("axis");
      joint.axis = Triple(ax ? ax->Attribute("xyz") : nullptr, Vector3d::UnitX()).normalized();
      is_child[joint.child] = true;
      below_[j->FirstChildElement("parent")->Attribute("link")].push_back(joint);
    }
    for (const auto& kv : links_)
      if (!is_child.count(kv.first)) root_ = kv.first;
    n_ = CountMoving(root_);
  }

  int n() const { return n_; }

  // Every link's pose in the root frame at q (rad or m).
  std::map<std::string, Isometry3d> Poses(const VectorXd& q) const {
    std::map<std::string, Isometry3d> pose;
    int k = 0;
    Walk(root_, Isometry3d::Identity(), q, &k, &pose);
    return pose;
  }

  // Kinetic energy 1/2 sum (m |v_c|^2 + w' I w), v_c and w from central differences of Poses
  // along qd (h small: second-order accurate).
  double Kinetic(const VectorXd& q, const VectorXd& qd) const {
    const double h = 1e-6;
    const auto plus = Poses(q + h * qd), minus = Poses(q - h * qd), at = Poses(q);
    double t = 0.0;
    for (const auto& kv : links_) {
      const Link& l = kv.second;
      if (l.mass == 0.0 && l.inertia.isZero()) continue;
      const Isometry3d cp = plus.at(kv.first) * l.com, cm = minus.at(kv.first) * l.com;
      const Isometry3d c0 = at.at(kv.first) * l.com;
      const Vector3d v = (cp.translation() - cm.translation()) / (2 * h);
      const Matrix3d dR = (cp.linear() - cm.linear()) / (2 * h);
      const Matrix3d W = dR * c0.linear().transpose();  // [w]x in the root frame
      const Vector3d w(W(2, 1), W(0, 2), W(1, 0));
      const Vector3d wb = c0.linear().transpose() * w;  // in the inertial frame
      t += 0.5 * (l.mass * v.squaredNorm() + wb.dot(l.inertia * wb));
    }
    return t;
  }

  // H(i, j) from the kinetic energy: T(e_i + e_j) - T(e_i) - T(e_j) (T is quadratic in qd).
  MatrixXd InertiaFromEnergy(const VectorXd& q) const {
    MatrixXd H(n_, n_);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j) {
        const VectorXd ei = VectorXd::Unit(n_, i), ej = VectorXd::Unit(n_, j);
        H(i, j) = Kinetic(q, ei + ej) - Kinetic(q, ei) - Kinetic(q, ej);
      }
    return H;
  }

  // V = -sum m g . c.
  double Potential(const VectorXd& q, const Vector3d& gravity) const {
    const auto at = Poses(q);
    double v = 0.0;
    for (const auto& kv : links_) v -= kv.second.mass * gravity.dot((at.at(kv.first) * kv.second.com).translation());
    return v;
  }

 private:
  struct Joint {
    std::string type, child;
    Isometry3d origin;
    Vector3d axis;
  };
  struct Link {
    double mass = 0;
    Isometry3d com = Isometry3d::Identity();
    Matrix3d inertia = Matrix3d::Zero();
  };

  int CountMoving(const std::string& link) const {
    int count = 0;
    if (!below_.count(link)) return 0;
    for (const Joint& j : below_.at(link)) count += (j.type != "fixed") + CountMoving(j.child);
    return count;
  }

  void Walk(const std::string& link, const Isometry3d& X, const VectorXd& q, int* k,
            std::map<std::string, Isometry3d>* pose) const {
    (*pose)[link] = X;
    if (!below_.count(link)) return;
    for (const Joint& j : below_.at(link)) {
      Isometry3d motion = Isometry3d::Identity();
      if (j.type == "prismatic") {
        motion.translation() = q[(*k)++] * j.axis;
      } else if (j.type != "fixed") {
        motion.linear() = Eigen::AngleAxisd(q[(*k)++], j.axis).toRotationMatrix();
      }
      Walk(j.child, X * j.origin * motion, q, k, pose);
    }
  }

  tinyxml2::XMLDocument doc_;
  std::map<std::string, Link> links_;
  std::map<std::string, std::vector<Joint>> below_;
  std::string root_;
  int n_ = 0;
};

std::string ReadFile(const char* path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A random n-joint chain: joint i prismatic where `prismatic[i]`, else revolute; tilted axes,
// rpy placements, full inertia tensors, a fixed tool frame "ee" and a fixed side link "side".
std::string RandomMixedChain(std::mt19937& rng, const std::vector<bool>& prismatic) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> pos(0.1, 1.0);
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?><robot name=\"mixed\"><link name=\"base\"/>";
  std::string parent = "base";
  for (std::size_t i = 0; i < prismatic.size(); ++i) {
    const std::string link = "r" + std::to_string(i);
    Matrix3d A;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(r, c) = 0.3 * u(rng);
    const Matrix3d I = A * A.transpose() + 0.01 * Matrix3d::Identity();
    s << "<link name=\"" << link << "\"><inertial><origin xyz=\"" << 0.3 * u(rng) << " "
      << 0.3 * u(rng) << " " << 0.3 * u(rng) << "\" rpy=\"" << u(rng) << " " << u(rng) << " "
      << u(rng) << "\"/><mass value=\"" << pos(rng) * 3 << "\"/><inertia ixx=\"" << I(0, 0)
      << "\" ixy=\"" << I(0, 1) << "\" ixz=\"" << I(0, 2) << "\" iyy=\"" << I(1, 1)
      << "\" iyz=\"" << I(1, 2) << "\" izz=\"" << I(2, 2) << "\"/></inertial></link>";
    s << "<joint name=\"q" << i << "\" type=\"" << (prismatic[i] ? "prismatic" : "revolute")
      << "\"><parent link=\"" << parent << "\"/><child link=\"" << link << "\"/><origin xyz=\""
      << 0.4 * u(rng) << " " << 0.4 * u(rng) << " " << 0.4 * u(rng) << "\" rpy=\"" << 2 * u(rng)
      << " " << 2 * u(rng) << " " << 2 * u(rng) << "\"/><axis xyz=\"" << u(rng) << " " << u(rng)
      << " " << u(rng) << "\"/><limit lower=\"-3\" upper=\"3\" velocity=\"1\" effort=\"1\"/></joint>";
    parent = link;
  }
  s << "<link name=\"ee\"/><joint name=\"eej\" type=\"fixed\"><parent link=\"" << parent
    << "\"/><child link=\"ee\"/><origin xyz=\"0.1 0.2 0.3\" rpy=\"0.3 0.2 0.1\"/></joint>"
    << "<link name=\"side\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"0.7\"/><inertia "
       "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.03\"/></inertial></link>"
    << "<joint name=\"sidej\" type=\"fixed\"><parent link=\"r1\"/><child link=\"side\"/>"
       "<origin xyz=\"0 0.1 0\" rpy=\"0.5 0 0\"/></joint>";
  s << "</robot>";
  return s.str();
}

// Checks the Model of `xml` against the RefChain oracles at `trials` random states; the frame
// terms for `frame`.
void CheckAgainstOracles(const std::string& xml, const std::string& frame, unsigned seed,
                         int trials) {
  const Model model = LoadUrdfString(xml);
  const RefChain ref(xml);
  const int n = model.nq;
  ASSERT_EQ(n, ref.n());
  Data d(model), e(model);
  const int fid = model.FrameId(frame);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < trials; ++trial) {
    VectorXd q(n), qd(n);
    for (int i = 0; i < n; ++i) {
      const double lo = std::max(model.q_min[i], -2.0), hi = std::min(model.q_max[i], 2.0);
      q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
      qd[i] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    }
    ComputeAll(model, d, fid, q, qd);
    const auto poses = ref.Poses(q);
    // Forward kinematics of every frame.
    for (std::size_t f = 0; f < model.frames.size(); ++f) {
      const Isometry3d X = FramePose(model, e, static_cast<int>(f), q);
      EXPECT_LT((X.matrix() - poses.at(model.frames[f].name).matrix()).norm(), 1e-12)
          << model.frames[f].name;
    }
    // J_pose by central differences of the independent kinematics.
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      const VectorXd ei = VectorXd::Unit(n, i);
      const Isometry3d Xp = ref.Poses(q + h * ei).at(frame), Xm = ref.Poses(q - h * ei).at(frame);
      const Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
      const Matrix3d W = (Xp.linear() - Xm.linear()) / (2 * h) * poses.at(frame).linear().transpose();
      const Vector3d w(W(2, 1), W(0, 2), W(1, 0));
      EXPECT_LT((v - d.J_pose.block<3, 1>(0, i)).norm(), 1e-8) << "linear column " << i;
      EXPECT_LT((w - d.J_pose.block<3, 1>(3, i)).norm(), 1e-8) << "angular column " << i;
    }
    // J' q' (the frame point's acceleration at qdd = 0) by the second difference along qd.
    const double h2 = 1e-4;
    const Vector3d acc = (ref.Poses(q + h2 * qd).at(frame).translation() -
                          2 * poses.at(frame).translation() +
                          ref.Poses(q - h2 * qd).at(frame).translation()) / (h2 * h2);
    EXPECT_LT((acc - d.Jdot_qd).norm(), 1e-5);
    // dJ_pose/dt by differences of the model's J_pose along qd; Jdot_pose qd = Jdot_qd_pose.
    MatrixXd Jdot(6, n);
    PoseJacobianDerivative(model, d, fid, qd, Jdot);
    ComputeKinematics(model, e, fid, q + h * qd);
    const MatrixXd Jp = e.J_pose;
    ComputeKinematics(model, e, fid, q - h * qd);
    EXPECT_LT((Jdot - (Jp - e.J_pose) / (2 * h)).norm(), 1e-7);
    EXPECT_LT((Jdot * qd - d.Jdot_qd_pose).norm(), 1e-12);
    // H from the kinetic energy, g from the potential energy.
    const MatrixXd H_ref = ref.InertiaFromEnergy(q);
    EXPECT_LT((d.H - H_ref).norm(), 1e-7 * (1.0 + H_ref.norm())) << "H\n" << d.H << "\nref\n" << H_ref;
    for (int i = 0; i < n; ++i) {
      const VectorXd ei = VectorXd::Unit(n, i);
      const double gi = (ref.Potential(q + h * ei, model.gravity) -
                         ref.Potential(q - h * ei, model.gravity)) / (2 * h);
      EXPECT_NEAR(d.g[i], gi, 1e-6 * (1.0 + std::abs(gi))) << "g " << i;
    }
    // c from Lagrange with the model's H: c = H' q' - dT/dq, T = 1/2 q' H q'.
    for (int i = 0; i < n; ++i) {
      const VectorXd ei = VectorXd::Unit(n, i);
      ComputeMassMatrix(model, e, q + h * ei);
      const double tp = 0.5 * qd.dot(e.H * qd);
      ComputeMassMatrix(model, e, q - h * ei);
      const double tm = 0.5 * qd.dot(e.H * qd);
      ComputeMassMatrix(model, e, q + h * qd);
      const VectorXd hp = e.H * qd;
      ComputeMassMatrix(model, e, q - h * qd);
      const VectorXd hm = e.H * qd;
      EXPECT_NEAR(d.c[i], (hp[i] - hm[i]) / (2 * h) - (tp - tm) / (2 * h), 1e-6) << "c " << i;
    }
    // Inverse dynamics = H qdd + c + g.
    VectorXd qdd(n), tau(n);
    for (int i = 0; i < n; ++i) qdd[i] = std::uniform_real_distribution<double>(-1, 1)(rng);
    InverseDynamics(model, e, q, qd, qdd, tau);
    EXPECT_LT((tau - (d.H * qdd + d.c + d.g)).norm(), 1e-10);
  }
}

TEST(RailUr5, JointTypesAndLimitsAsWritten) {
  const Model m = LoadUrdfFile(kRailUrdf);
  ASSERT_EQ(m.nq, 7);
  EXPECT_EQ(m.joint_names[0], "rail_joint");
  EXPECT_EQ(m.joint_type[0], JointType::kPrismatic);
  for (int i = 1; i < 7; ++i) EXPECT_EQ(m.joint_type[static_cast<std::size_t>(i)], JointType::kRevolute);
  // The rail's limits in m, m/s, m/s^2, N (models/ur5/ur5_rail.urdf).
  EXPECT_EQ(m.q_min[0], -0.5);
  EXPECT_EQ(m.q_max[0], 0.5);
  EXPECT_EQ(m.qd_max[0], 0.5);
  EXPECT_EQ(m.qdd_max[0], 2.0);
  EXPECT_EQ(m.tau_max[0], 500.0);
  // The carriage (10 kg) and the UR5's base_link (4 kg) ride on the rail's body.
  EXPECT_NEAR(m.mass[0], 14.0, 1e-12);
  EXPECT_EQ(m.frames[static_cast<std::size_t>(m.FrameId("base_link"))].link, 0);
  EXPECT_EQ(m.frames[static_cast<std::size_t>(m.FrameId("world"))].link, -1);
}

TEST(RailUr5, MatchesIndependentOracles) {
  CheckAgainstOracles(ReadFile(kRailUrdf), "tool0", 24, 6);
}

class MixedChainTest : public ::testing::TestWithParam<int> {};

TEST_P(MixedChainTest, MatchesIndependentOracles) {
  std::mt19937 rng(static_cast<unsigned>(2400 + GetParam()));
  // Prismatic joints at the root, in the middle, at the tip and in a row.
  const std::vector<std::vector<bool>> layouts = {
      {true, false, false, false, false},
      {false, true, false, true, false},
      {false, false, true, true, false},
      {true, false, false, false, true}};
  const std::string xml = RandomMixedChain(rng, layouts[static_cast<std::size_t>(GetParam())]);
  CheckAgainstOracles(xml, "ee", static_cast<unsigned>(GetParam()), 3);
}

INSTANTIATE_TEST_SUITE_P(Layouts, MixedChainTest, ::testing::Range(0, 4));

// Energy balance on the rail arm: along 0.5 s of RK4 motion under a constant torque,
// T + V changes by the work of tau: integral q'(tau) dt (an identity of the equations of motion
// that no single term checks).
TEST(RailUr5, EnergyBalanceAlongMotion) {
  const Model m = LoadUrdfFile(kRailUrdf);
  Data d(m);
  const int n = m.nq;
  VectorXd q(n), qd(n), tau(n);
  q << 0.1, 0.3, -1.2, 1.4, -1.0, -1.3, 0.2;
  qd << 0.2, -0.4, 0.5, 0.3, -0.6, 0.7, 0.4;
  tau << 30.0, 5.0, -8.0, 3.0, 1.0, -0.5, 0.2;
  auto energy = [&](const VectorXd& qq, const VectorXd& vv) {
    ComputeAll(m, d, 0, qq, vv);
    double v = 0.0;
    for (int i = 0; i < n; ++i) v -= m.mass[static_cast<std::size_t>(i)] * m.gravity.dot(d.com[static_cast<std::size_t>(i)]);
    return 0.5 * vv.dot(d.H * vv) + v;
  };
  auto accel = [&](const VectorXd& qq, const VectorXd& vv) {
    VectorXd a(n);
    ForwardDynamics(m, d, qq, vv, tau, a);
    return a;
  };
  const double dt = 1e-3;
  const double e0 = energy(q, qd);
  double work = 0.0;
  for (int k = 0; k < 500; ++k) {
    const VectorXd k1v = accel(q, qd), k1q = qd;
    const VectorXd k2v = accel(q + 0.5 * dt * k1q, qd + 0.5 * dt * k1v), k2q = qd + 0.5 * dt * k1v;
    const VectorXd k3v = accel(q + 0.5 * dt * k2q, qd + 0.5 * dt * k2v), k3q = qd + 0.5 * dt * k2v;
    const VectorXd k4v = accel(q + dt * k3q, qd + dt * k3v), k4q = qd + dt * k3v;
    const VectorXd dq = dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    work += tau.dot(dq);  // tau constant: its work is tau . (q1 - q0)
    q += dq;
    qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  const double e1 = energy(q, qd);
  EXPECT_NEAR(e1 - e0, work, 1e-6 * (1.0 + std::abs(work))) << "E0 " << e0 << " E1 " << e1;
  EXPECT_GT(std::abs(q[0] - 0.1), 0.01);  // the rail moved
}

}  // namespace
}  // namespace lvi::model
