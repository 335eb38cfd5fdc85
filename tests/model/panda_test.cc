// The Franka Emika Panda (models/panda/panda.urdf) against oracles written here:
//   - the URDF's own numbers, read in this test with tinyxml2 (masses, inertias, limits);
//   - an independent forward kinematics (4x4 transforms straight from the URDF's <origin>,
//     <axis> and joint types, no code shared with model/) for every link pose;
//   - H from the kinetic energy (sum of m Jc'Jc + Jw' I Jw, with Jacobians by finite
//     differences of that FK), g from the potential energy's gradient, c from the Christoffel
//     symbols of the model's CRBA H (so RNEA is checked against CRBA), J_pose and Jdot*qd and
//     dJ_pose/dt by finite differences.
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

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

const char* const kPandaUrdf = LVI_SOURCE_DIR "/models/panda/panda.urdf";

using ref::Origin;
using ref::Triple;

// The URDF as this test reads it.
struct RefJoint {
  std::string name, type, parent, child;
  Isometry3d origin;
  Vector3d axis;
  double lower = 0, upper = 0, velocity = 0, effort = 0;
};
struct RefLink {
  double mass = 0;
  Isometry3d com = Isometry3d::Identity();  // inertial origin in the link frame
  Matrix3d inertia = Matrix3d::Zero();      // about the COM, inertial-origin axes
};

class RefPanda {
 public:
  RefPanda() {
    EXPECT_EQ(doc_.LoadFile(kPandaUrdf), tinyxml2::XML_SUCCESS);
    const tinyxml2::XMLElement* robot = doc_.FirstChildElement("robot");
    for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      RefLink link;
      if (auto* in = l->FirstChildElement("inertial")) {
        link.mass = in->FirstChildElement("mass")->DoubleAttribute("value");
        link.com = Origin(in);
        auto* I = in->FirstChildElement("inertia");
        const double xx = I->DoubleAttribute("ixx"), xy = I->DoubleAttribute("ixy"),
                     xz = I->DoubleAttribute("ixz"), yy = I->DoubleAttribute("iyy"),
                     yz = I->DoubleAttribute("iyz"), zz = I->DoubleAttribute("izz");
        link.inertia << xx, xy, xz, xy, yy, yz, xz, yz, zz;
      }
      links[l->Attribute("name")] = link;
    }
    for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      RefJoint joint;
      joint.name = j->Attribute("name");
      joint.type = j->Attribute("type");
      joint.parent = j->FirstChildElement("parent")->Attribute("link");
      joint.child = j->FirstChildElement("child")->Attribute("link");
      joint.origin = Origin(j);
      auto* ax = j->FirstChildElement("axis");
      joint.axis = Triple(ax ? ax->Attribute("xyz") : nullptr, Vector3d::UnitX()).normalized();
      if (auto* lim = j->FirstChildElement("limit")) {
        joint.lower = lim->DoubleAttribute("lower");
        joint.upper = lim->DoubleAttribute("upper");
        joint.velocity = lim->DoubleAttribute("velocity");
        joint.effort = lim->DoubleAttribute("effort");
      }
      if (joint.type == "revolute") revolute.push_back(joint.name);
      joints.push_back(joint);
    }
  }

  // Every link's pose in the base (panda_link0) frame.
  std::map<std::string, Isometry3d> Poses(const VectorXd& q) const {
    std::map<std::string, Isometry3d> pose;
    pose["panda_link0"] = Isometry3d::Identity();
    bool grew = true;
    while (grew) {
      grew = false;
      for (const RefJoint& j : joints) {
        if (pose.count(j.child) || !pose.count(j.parent)) continue;
        Isometry3d motion = Isometry3d::Identity();
        if (j.type == "revolute") {
          int k = 0;
          while (revolute[static_cast<std::size_t>(k)] != j.name) ++k;
          motion.linear() = Eigen::AngleAxisd(q[k], j.axis).toRotationMatrix();
        }
        pose[j.child] = pose[j.parent] * j.origin * motion;
        grew = true;
      }
    }
    return pose;
  }

  std::map<std::string, RefLink> links;
  std::vector<RefJoint> joints;
  std::vector<std::string> revolute;

 private:
  tinyxml2::XMLDocument doc_;
};

// Rotation vector of R by Eigen's AngleAxis (independent of control::LogSO3).
Vector3d RotVec(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

class PandaTest : public ::testing::Test {
 protected:
  PandaTest() : model_(LoadUrdfFile(kPandaUrdf)), data_(model_) {
    tcp_ = model_.FrameId("panda_hand_tcp");
  }
  VectorXd RandomQ(std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(0.05, 0.95);
    VectorXd q(model_.nq);
    for (int i = 0; i < model_.nq; ++i)
      q[i] = model_.q_min[i] + (model_.q_max[i] - model_.q_min[i]) * u(rng);
    return q;
  }
  VectorXd RandomQd(std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    VectorXd qd(model_.nq);
    for (int i = 0; i < model_.nq; ++i) qd[i] = u(rng);
    return qd;
  }
  // Mass-weighted bodies of the reference: every link below the root with its COM pose.
  struct Body { double m; Vector3d c; Matrix3d R; Matrix3d I; };
  std::vector<Body> Bodies(const VectorXd& q) const {
    std::vector<Body> out;
    for (const auto& [name, pose] : ref_.Poses(q)) {
      if (name == "panda_link0") continue;  // the base does not move
      const RefLink& l = ref_.links.at(name);
      const Isometry3d X = pose * l.com;
      out.push_back(Body{l.mass, X.translation(), X.linear(), l.inertia});
    }
    return out;
  }

  RefPanda ref_;
  Model model_;
  Data data_;
  int tcp_ = -1;
};

TEST_F(PandaTest, TheUrdfsOwnNumbers) {
  ASSERT_EQ(model_.nq, 7);
  ASSERT_EQ(ref_.revolute.size(), 7u);
  double total = 0.0;
  for (const auto& [name, link] : ref_.links)
    if (name != "panda_link0") total += link.mass;
  double model_total = 0.0;
  for (double m : model_.mass) model_total += m;
  EXPECT_NEAR(model_total, total, 1e-12);
  // Bodies 0..5 are single links (link1..link6): mass, COM and inertia exactly as written.
  for (int i = 0; i < 6; ++i) {
    const RefLink& l = ref_.links.at("panda_link" + std::to_string(i + 1));
    EXPECT_NEAR(model_.mass[static_cast<std::size_t>(i)], l.mass, 1e-15) << i;
    EXPECT_LT((model_.com[static_cast<std::size_t>(i)] - l.com.translation()).norm(), 1e-15) << i;
    EXPECT_LT((model_.inertia_com[static_cast<std::size_t>(i)] - l.inertia).norm(), 1e-15) << i;
  }
  // Body 6: link7 + link8 + hand + tcp + both fingers, lumped.
  const double m6 = ref_.links.at("panda_link7").mass + ref_.links.at("panda_link8").mass +
                    ref_.links.at("panda_hand").mass + ref_.links.at("panda_hand_tcp").mass +
                    ref_.links.at("panda_leftfinger").mass + ref_.links.at("panda_rightfinger").mass;
  EXPECT_NEAR(model_.mass[6], m6, 1e-12);
  const double acc[] = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};  // Franka's published values
  for (int i = 0; i < 7; ++i) {
    const RefJoint* j = nullptr;
    for (const RefJoint& r : ref_.joints)
      if (r.name == ref_.revolute[static_cast<std::size_t>(i)]) j = &r;
    ASSERT_NE(j, nullptr);
    EXPECT_EQ(model_.joint_names[static_cast<std::size_t>(i)], j->name);
    EXPECT_EQ(model_.q_min[i], j->lower);
    EXPECT_EQ(model_.q_max[i], j->upper);
    EXPECT_EQ(model_.qd_max[i], j->velocity);
    EXPECT_EQ(model_.tau_max[i], j->effort);
    EXPECT_EQ(model_.qdd_max[i], acc[i]);
    EXPECT_EQ(model_.armature[i], 0.0);  // no rotor inertia published (docs/MODEL.md)
  }
}

std::string LoadError(const std::string& xml) {
  try {
    LoadUrdfString(xml);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "(no error)";
}

// The fingers are a fixed side branch (models/panda/README.md): frames on body 6 where the
// independent kinematics puts them, and the original's prismatic + <mimic> fingers are refused
// with a line that says why.
TEST_F(PandaTest, FingersAreAFixedSideBranchOfFrames) {
  Data d(model_);
  std::mt19937 rng(24);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd q = RandomQ(rng);
    const auto poses = ref_.Poses(q);
    for (const char* finger : {"panda_leftfinger", "panda_rightfinger"}) {
      const int id = model_.FrameId(finger);
      EXPECT_EQ(model_.frames[static_cast<std::size_t>(id)].link, 6);
      const Isometry3d X = FramePose(model_, d, id, q);
      EXPECT_LT((X.matrix() - poses.at(finger).matrix()).norm(), 1e-13) << finger;
    }
  }
  std::ifstream in(kPandaUrdf);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  for (const char* j : {"panda_finger_joint1", "panda_finger_joint2"}) {
    const std::string from = std::string("name=\"") + j + "\" type=\"fixed\"";
    const std::size_t at = xml.find(from);
    ASSERT_NE(at, std::string::npos);
    xml.replace(at, from.size(), std::string("name=\"") + j + "\" type=\"prismatic\"");
  }
  // Two moving joints below the hand: a second moving chain.
  EXPECT_NE(LoadError(xml).find("second moving chain"), std::string::npos) << LoadError(xml);
  const std::string tag = "<joint name=\"panda_finger_joint2\" type=\"prismatic\">";
  xml.replace(xml.find(tag), tag.size(), tag + "<mimic joint=\"panda_finger_joint1\"/>");
  EXPECT_NE(LoadError(xml).find("<mimic> joints are not supported"), std::string::npos)
      << LoadError(xml);
}

TEST_F(PandaTest, FramesMatchTheIndependentKinematics) {
  std::mt19937 rng(14);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(rng);
    const auto poses = ref_.Poses(q);
    for (const auto& [name, X] : poses) {
      const Isometry3d Y = FramePose(model_, data_, model_.FrameId(name), q);
      EXPECT_LT((Y.translation() - X.translation()).norm(), 1e-13) << name;
      EXPECT_LT((Y.linear() - X.linear()).norm(), 1e-13) << name;
    }
    ComputeKinematics(model_, data_, tcp_, q);
    EXPECT_LT((data_.R - poses.at("panda_hand_tcp").linear()).norm(), 1e-13);
    EXPECT_LT((data_.p - poses.at("panda_hand_tcp").translation()).norm(), 1e-13);
  }
}

TEST_F(PandaTest, PoseJacobianByFiniteDifferencesOfTheReference) {
  std::mt19937 rng(15);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = RandomQ(rng);
    for (const char* frame : {"panda_hand_tcp", "panda_link4", "panda_link7", "panda_rightfinger"}) {
      ComputeKinematics(model_, data_, model_.FrameId(frame), q);
      for (int i = 0; i < 7; ++i) {
        VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Isometry3d Xp = ref_.Poses(qp).at(frame), Xm = ref_.Poses(qm).at(frame);
        const Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
        const Vector3d w = RotVec(Xp.linear() * Xm.linear().transpose()) / (2 * h);
        EXPECT_LT((data_.J_pose.block<3, 1>(0, i) - v).norm(), 1e-8) << frame << " col " << i;
        EXPECT_LT((data_.J_pose.block<3, 1>(3, i) - w).norm(), 1e-8) << frame << " col " << i;
      }
      EXPECT_EQ(data_.J_pose.topRows<3>(), data_.J);
    }
  }
}

TEST_F(PandaTest, InertiaFromKineticEnergyAndGravityFromPotential) {
  std::mt19937 rng(16);
  const double h = 1e-6;
  for (int trial = 0; trial < 6; ++trial) {
    const VectorXd q = RandomQ(rng);
    // H = sum m Jc'Jc + Jw' (R I R') Jw, Jacobians by central differences of the reference FK.
    std::vector<Body> base = Bodies(q);
    std::vector<MatrixXd> Jc(base.size(), MatrixXd::Zero(3, 7)), Jw(base.size(), MatrixXd::Zero(3, 7));
    VectorXd g_ref(7);
    for (int i = 0; i < 7; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const std::vector<Body> bp = Bodies(qp), bm = Bodies(qm);
      double Vp = 0.0, Vm = 0.0;
      for (std::size_t b = 0; b < base.size(); ++b) {
        Jc[b].col(i) = (bp[b].c - bm[b].c) / (2 * h);
        Jw[b].col(i) = RotVec(bp[b].R * bm[b].R.transpose()) / (2 * h);
        Vp -= bp[b].m * model_.gravity.dot(bp[b].c);
        Vm -= bm[b].m * model_.gravity.dot(bm[b].c);
      }
      g_ref[i] = (Vp - Vm) / (2 * h);
    }
    MatrixXd H_ref = MatrixXd::Zero(7, 7);
    for (std::size_t b = 0; b < base.size(); ++b) {
      const Matrix3d I = base[b].R * base[b].I * base[b].R.transpose();
      H_ref += base[b].m * Jc[b].transpose() * Jc[b] + Jw[b].transpose() * I * Jw[b];
    }
    ComputeDynamics(model_, data_, q, VectorXd::Zero(7));
    EXPECT_LT((data_.H - H_ref).cwiseAbs().maxCoeff(), 1e-7) << "H\n" << data_.H << "\nref\n" << H_ref;
    EXPECT_LT((data_.g - g_ref).cwiseAbs().maxCoeff(), 1e-6) << data_.g.transpose() << " vs " << g_ref.transpose();
  }
}

TEST_F(PandaTest, CoriolisFromChristoffelSymbolsOfCrba) {
  // RNEA's c against c_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) qd_j qd_k with H from CRBA;
  // this is also the skew-symmetry of Hdot - 2C along qd (qd' c = 1/2 qd' Hdot qd).
  std::mt19937 rng(17);
  const double h = 1e-6;
  for (int trial = 0; trial < 6; ++trial) {
    const VectorXd q = RandomQ(rng), qd = RandomQd(rng);
    std::vector<MatrixXd> dH(7);
    for (int k = 0; k < 7; ++k) {
      VectorXd qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      ComputeMassMatrix(model_, data_, qp);
      const MatrixXd Hp = data_.H;
      ComputeMassMatrix(model_, data_, qm);
      dH[static_cast<std::size_t>(k)] = (Hp - data_.H) / (2 * h);
    }
    VectorXd c_ref = VectorXd::Zero(7);
    MatrixXd Hdot = MatrixXd::Zero(7, 7);
    for (int k = 0; k < 7; ++k) Hdot += dH[static_cast<std::size_t>(k)] * qd[k];
    for (int i = 0; i < 7; ++i)
      for (int j = 0; j < 7; ++j)
        for (int k = 0; k < 7; ++k)
          c_ref[i] += (dH[static_cast<std::size_t>(k)](i, j) -
                       0.5 * dH[static_cast<std::size_t>(i)](j, k)) * qd[j] * qd[k];
    ComputeDynamics(model_, data_, q, qd);
    EXPECT_LT((data_.c - c_ref).cwiseAbs().maxCoeff(), 1e-6) << data_.c.transpose() << "\n" << c_ref.transpose();
    EXPECT_NEAR(qd.dot(data_.c), 0.5 * qd.dot(Hdot * qd), 1e-6);
    // Inverse dynamics (RNEA with qdd) = H qdd + c + g.
    const VectorXd qdd = RandomQd(rng);
    VectorXd tau;
    InverseDynamics(model_, data_, q, qd, qdd, tau);
    ComputeDynamics(model_, data_, q, qd);
    EXPECT_LT((tau - (data_.H * qdd + data_.c + data_.g)).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST_F(PandaTest, PoseJdotQdAndJdotByFiniteDifferences) {
  std::mt19937 rng(18);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = RandomQ(rng), qd = RandomQd(rng);
    for (const char* frame : {"panda_hand_tcp", "panda_link5"}) {
      const int f = model_.FrameId(frame);
      ComputeKinematics(model_, data_, f, q + h * qd);
      const MatrixXd Jp = data_.J_pose;
      ComputeKinematics(model_, data_, f, q - h * qd);
      const MatrixXd Jdot_fd = (Jp - data_.J_pose) / (2 * h);
      ComputeAll(model_, data_, f, q, qd);
      MatrixXd Jdot;
      PoseJacobianDerivative(model_, data_, f, qd, Jdot);
      EXPECT_LT((Jdot - Jdot_fd).cwiseAbs().maxCoeff(), 1e-7) << frame;
      EXPECT_LT((data_.Jdot_qd_pose - Jdot_fd * qd).cwiseAbs().maxCoeff(), 1e-6) << frame;
      EXPECT_LT((Jdot * qd - data_.Jdot_qd_pose).cwiseAbs().maxCoeff(), 1e-12) << frame;
      EXPECT_EQ(data_.Jdot_qd_pose.head<3>(), data_.Jdot_qd);
    }
  }
}

TEST_F(PandaTest, EnergyBalanceAlongATrajectory) {
  // q' (tau - g) = d/dt (1/2 q' H q'): integrate the model's forward dynamics under a smooth
  // torque and compare the kinetic energy change with the work of tau - g (trapezoid rule).
  VectorXd q(7);
  q << 0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4;
  VectorXd qd = VectorXd::Zero(7), qdd(7), tau(7);
  const double dt = 1e-4;
  auto torque = [&](double t) {
    for (int i = 0; i < 7; ++i) tau[i] = 2.0 * std::sin(3.0 * t + i);
  };
  auto power = [&](double t, const VectorXd& qq, const VectorXd& vv) {
    torque(t);
    ComputeGravity(model_, data_, qq);
    return vv.dot(tau - data_.g);
  };
  double work = 0.0;
  double t = 0.0;
  for (int k = 0; k < 5000; ++k) {
    // RK4 of (q, qd), work by Simpson on the same stages.
    auto f = [&](double tt, const VectorXd& qq, const VectorXd& vv) {
      torque(tt);
      VectorXd a(7);
      ForwardDynamics(model_, data_, qq, vv, tau, a);
      return a;
    };
    const VectorXd a1 = f(t, q, qd);
    const VectorXd q2 = q + 0.5 * dt * qd, v2 = qd + 0.5 * dt * a1;
    const VectorXd a2 = f(t + dt / 2, q2, v2);
    const VectorXd q3 = q + 0.5 * dt * v2, v3 = qd + 0.5 * dt * a2;
    const VectorXd a3 = f(t + dt / 2, q3, v3);
    const VectorXd q4 = q + dt * v3, v4 = qd + dt * a3;
    const VectorXd a4 = f(t + dt, q4, v4);
    const double p1 = power(t, q, qd), p2 = power(t + dt / 2, q2, v2),
                 p3 = power(t + dt / 2, q3, v3), p4 = power(t + dt, q4, v4);
    work += dt / 6.0 * (p1 + 2 * p2 + 2 * p3 + p4);
    q += dt / 6.0 * (qd + 2 * v2 + 2 * v3 + v4);
    qd += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    t += dt;
  }
  ComputeMassMatrix(model_, data_, q);
  const double kinetic = 0.5 * qd.dot(data_.H * qd);
  ASSERT_GT(kinetic, 0.1);  // the motion is not trivial
  EXPECT_NEAR(kinetic, work, 1e-6 * kinetic);
}

}  // namespace
}  // namespace lvi::model
