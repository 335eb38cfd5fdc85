// URDF loading: a planar 2-link arm with closed-form dynamics, fixed-joint lumping, a random
// generic chain checked against finite differences of energy, extras (transmissions,
// acceleration limits) and the error cases.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "model/arm_model.h"

namespace lvi::model {
namespace {

using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kL1 = 0.7, kLc1 = 0.3, kLc2 = 0.25, kM1 = 2.0, kM2 = 1.5, kI1 = 0.05,
                 kI2 = 0.03, kG0 = 9.81;

std::string Link(const std::string& name, double mass, double cx, double iyy) {
  std::ostringstream s;
  s << "<link name=\"" << name << "\"><inertial><origin xyz=\"" << cx
    << " 0 0\" rpy=\"0 0 0\"/><mass value=\"" << mass << "\"/><inertia ixx=\"0.01\" ixy=\"0\" "
    << "ixz=\"0\" iyy=\"" << iyy << "\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n";
  return s.str();
}

std::string Joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, double x, const std::string& extra = "") {
  std::ostringstream s;
  s << "<joint name=\"" << name << "\" type=\"" << type << "\"><parent link=\"" << parent
    << "\"/><child link=\"" << child << "\"/><origin xyz=\"" << x << " 0 0\" rpy=\"0 0 0\"/>";
  if (type != "fixed") {
    s << "<axis xyz=\"0 1 0\"/>";
    if (type != "continuous") s << "<limit lower=\"-3\" upper=\"3\" velocity=\"4\" effort=\"50\"/>";
  }
  s << extra << "</joint>\n";
  return s.str();
}

const char* kTransmission1 = R"(
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>x</hardwareInterface></joint>
    <actuator name="m1"><drake:rotor_inertia value="0.001"/><drake:gear_ratio value="-10"/>
      <lvictl:viscous_friction value="0.002"/>
      <lvictl:coulomb_friction positive="0.1" negative="-0.2"/></actuator>
  </transmission>)";

std::string Robot(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"planar\" xmlns:drake=\"http://drake.mit.edu\" "
         "xmlns:lvictl=\"https://github.com/lvictl/lvictl\">\n<link name=\"base\"/>\n" +
         body + "</robot>\n";
}

std::string PlanarTwoLink() {
  return Robot(Link("l1", kM1, kLc1, kI1) + Link("l2", kM2, kLc2, kI2) + "<link name=\"tip\"/>" +
               Joint("j1", "revolute", "base", "l1", 0.0, "<lvictl:limits acceleration=\"7.5\"/>") +
               Joint("j2", "continuous", "l1", "l2", kL1) +
               Joint("tip_joint", "fixed", "l2", "tip", 0.5) + kTransmission1);
}

std::string ErrorOf(const std::string& xml) {
  try {
    LoadUrdfString(xml);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "(no error)";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(PlanarTwoLink, ClosedFormDynamics) {
  const Model model = LoadUrdfString(PlanarTwoLink());
  ASSERT_EQ(model.nq, 2);
  Data data(model);
  const int tip = model.FrameId("tip");
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  const double arm1 = 100.0 * 0.001;  // G^2 Jm of joint 1; joint 2 has no transmission
  for (int trial = 0; trial < 50; ++trial) {
    VectorXd q(2), qd(2);
    q << u(rng), u(rng);
    qd << u(rng), u(rng);
    ComputeAll(model, data, tip, q, qd);
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
    const double h11 = kI1 + kI2 + kM1 * kLc1 * kLc1 +
                       kM2 * (kL1 * kL1 + kLc2 * kLc2 + 2 * kL1 * kLc2 * c2) + arm1;
    const double h12 = kI2 + kM2 * (kLc2 * kLc2 + kL1 * kLc2 * c2);
    const double h22 = kI2 + kM2 * kLc2 * kLc2;
    EXPECT_NEAR(data.H(0, 0), h11, 1e-12);
    EXPECT_NEAR(data.H(0, 1), h12, 1e-12);
    EXPECT_NEAR(data.H(1, 0), h12, 1e-12);
    EXPECT_NEAR(data.H(1, 1), h22, 1e-12);
    const double hh = kM2 * kL1 * kLc2 * s2;
    EXPECT_NEAR(data.c[0], -hh * (2 * qd[0] * qd[1] + qd[1] * qd[1]), 1e-12);
    EXPECT_NEAR(data.c[1], hh * qd[0] * qd[0], 1e-12);
    // Rotation about +y takes x to (cos q, 0, -sin q): height of a point at x = l is -l sin q.
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    EXPECT_NEAR(data.g[0], -kG0 * ((kM1 * kLc1 + kM2 * kL1) * c1 + kM2 * kLc2 * c12), 1e-12);
    EXPECT_NEAR(data.g[1], -kG0 * kM2 * kLc2 * c12, 1e-12);
    // Tip 0.5 m beyond joint 2.
    const double a1 = q[0], a12 = q[0] + q[1];
    const Vector3d p(kL1 * std::cos(a1) + 0.5 * std::cos(a12), 0.0,
                     -kL1 * std::sin(a1) - 0.5 * std::sin(a12));
    EXPECT_LT((data.p - p).norm(), 1e-12);
    MatrixXd J(3, 2);
    J << -kL1 * std::sin(a1) - 0.5 * std::sin(a12), -0.5 * std::sin(a12), 0, 0,
        -kL1 * std::cos(a1) - 0.5 * std::cos(a12), -0.5 * std::cos(a12);
    EXPECT_LT((data.J - J).norm(), 1e-12);
  }
}

TEST(PlanarTwoLink, LimitsAndExtras) {
  const Model model = LoadUrdfString(PlanarTwoLink());
  EXPECT_EQ(model.name, "planar");
  EXPECT_EQ(model.joint_names, (std::vector<std::string>{"j1", "j2"}));
  EXPECT_EQ(model.link_names, (std::vector<std::string>{"l1", "l2"}));
  EXPECT_DOUBLE_EQ(model.q_min[0], -3.0);
  EXPECT_DOUBLE_EQ(model.q_max[0], 3.0);
  EXPECT_TRUE(std::isinf(model.q_min[1]) && model.q_min[1] < 0);  // continuous
  EXPECT_TRUE(std::isinf(model.q_max[1]) && model.q_max[1] > 0);
  EXPECT_DOUBLE_EQ(model.qd_max[0], 4.0);
  EXPECT_TRUE(std::isinf(model.qd_max[1]));  // continuous without <limit>
  EXPECT_DOUBLE_EQ(model.tau_max[0], 50.0);
  EXPECT_DOUBLE_EQ(model.qdd_max[0], 7.5);
  EXPECT_TRUE(std::isinf(model.qdd_max[1]));  // no <lvictl:limits>: +inf
  EXPECT_DOUBLE_EQ(model.actuators[0].rotor_inertia, 0.001);
  EXPECT_DOUBLE_EQ(model.actuators[0].gear_ratio, -10.0);
  EXPECT_DOUBLE_EQ(model.actuators[0].viscous, 0.002);
  EXPECT_DOUBLE_EQ(model.actuators[0].coulomb_pos, 0.1);
  EXPECT_DOUBLE_EQ(model.actuators[0].coulomb_neg, -0.2);
  EXPECT_NEAR(model.armature[0], 0.1, 1e-15);
  EXPECT_EQ(model.armature[1], 0.0);  // no transmission: zero armature
  EXPECT_EQ(model.actuators[1].gear_ratio, 1.0);
  // Frames: base (on the base), l1, l2, tip (fixed to l2, 0.5 m along x).
  ASSERT_EQ(model.frames.size(), 4u);
  const Frame& tip = model.frames[static_cast<size_t>(model.FrameId("tip"))];
  EXPECT_EQ(tip.link, 1);
  EXPECT_TRUE(tip.placement.translation().isApprox(Vector3d(0.5, 0, 0)));
  EXPECT_EQ(model.frames[static_cast<size_t>(model.FrameId("base"))].link, -1);
}

TEST(PlanarTwoLink, FixedJointsLumpInertia) {
  // Link 2 split into two halves joined by a fixed joint, with the second half's COM placed
  // so that the lumped body equals the original one (mass 1.5 at 0.25, Iyy 0.03 about COM).
  // Halves: 0.75 kg at 0.15 and 0.75 kg at 0.35 (origin of l2b at 0.2, COM 0.15 in it).
  // Parallel axis: each half's Iyy_h + 0.75 * 0.1^2 summed gives 0.03 -> Iyy_h = 0.0075.
  const std::string xml =
      Robot(Link("l1", kM1, kLc1, kI1) + Link("l2", 0.75, 0.15, 0.0075) +
            Link("l2b", 0.75, 0.15, 0.0075) + Joint("j1", "revolute", "base", "l1", 0.0) +
            Joint("j2", "revolute", "l1", "l2", kL1) + Joint("fx", "fixed", "l2", "l2b", 0.2));
  const Model split = LoadUrdfString(xml);
  const Model whole = LoadUrdfString(PlanarTwoLink());
  ASSERT_EQ(split.nq, 2);
  EXPECT_DOUBLE_EQ(split.mass[1], 1.5);
  EXPECT_NEAR(split.com[1].x(), 0.25, 1e-15);
  EXPECT_NEAR(split.inertia_com[1](1, 1), 0.03, 1e-15);
  // The ixx/izz halves (0.01 each) add; the fixed link is also a frame on body 1.
  EXPECT_NEAR(split.inertia_com[1](0, 0), 0.02, 1e-15);
  EXPECT_EQ(split.frames[static_cast<size_t>(split.FrameId("l2b"))].link, 1);
  Data ds(split), dw(whole);
  VectorXd q(2), qd(2);
  q << 0.4, -1.1;
  qd << 0.7, 0.2;
  ComputeAll(split, ds, split.FrameId("l2"), q, qd);
  ComputeAll(whole, dw, whole.FrameId("l2"), q, qd);
  // `whole` carries joint 1's transmission (armature 0.1), `split` none.
  const MatrixXd arm = whole.armature.asDiagonal();
  EXPECT_LT((ds.H + arm - dw.H).norm(), 1e-12);
  EXPECT_LT((ds.c - dw.c).norm(), 1e-12);
  EXPECT_LT((ds.g - dw.g).norm(), 1e-12);
}

// A random 5-joint chain with tilted axes, rpy placements and full inertia tensors. H, c
// and g are checked against finite differences of the energies (Lagrange), J and Jdot*qd
// against finite differences of the position: nothing shares code with the algorithms.
std::string RandomChain(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> pos(0.1, 1.0);
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?><robot name=\"random\"><link name=\"base\"/>";
  std::string parent = "base";
  for (int i = 0; i < n; ++i) {
    const std::string link = "r" + std::to_string(i);
    // A positive-definite inertia tensor: A A^T + 0.01 I.
    Eigen::Matrix3d A;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(r, c) = 0.3 * u(rng);
    const Eigen::Matrix3d I = A * A.transpose() + 0.01 * Eigen::Matrix3d::Identity();
    s << "<link name=\"" << link << "\"><inertial><origin xyz=\"" << 0.3 * u(rng) << " "
      << 0.3 * u(rng) << " " << 0.3 * u(rng) << "\" rpy=\"" << u(rng) << " " << u(rng) << " "
      << u(rng) << "\"/><mass value=\"" << pos(rng) * 3 << "\"/><inertia ixx=\"" << I(0, 0)
      << "\" ixy=\"" << I(0, 1) << "\" ixz=\"" << I(0, 2) << "\" iyy=\"" << I(1, 1)
      << "\" iyz=\"" << I(1, 2) << "\" izz=\"" << I(2, 2) << "\"/></inertial></link>";
    s << "<joint name=\"q" << i << "\" type=\"revolute\"><parent link=\"" << parent
      << "\"/><child link=\"" << link << "\"/><origin xyz=\"" << 0.4 * u(rng) << " "
      << 0.4 * u(rng) << " " << 0.4 * u(rng) << "\" rpy=\"" << 2 * u(rng) << " " << 2 * u(rng)
      << " " << 2 * u(rng) << "\"/><axis xyz=\"" << u(rng) << " " << u(rng) << " " << u(rng)
      << "\"/><limit lower=\"-3\" upper=\"3\" velocity=\"1\" effort=\"1\"/></joint>";
    parent = link;
  }
  s << "<link name=\"ee\"/><joint name=\"eej\" type=\"fixed\"><parent link=\"" << parent
    << "\"/><child link=\"ee\"/><origin xyz=\"0.1 0.2 0.3\" rpy=\"0.3 0.2 0.1\"/></joint>";
  s << "</robot>";
  return s.str();
}

class RandomChainTest : public ::testing::TestWithParam<int> {};

TEST_P(RandomChainTest, MatchesFiniteDifferencesOfEnergy) {
  std::mt19937 rng(static_cast<unsigned>(1000 + GetParam()));
  const int n = 5;
  const Model model = LoadUrdfString(RandomChain(rng, n));
  ASSERT_EQ(model.nq, n);
  Data data(model), d(model);
  const int ee = model.FrameId("ee");
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  VectorXd q(n), qd(n);
  for (int i = 0; i < n; ++i) {
    q[i] = u(rng);
    qd[i] = u(rng);
  }
  ComputeAll(model, data, ee, q, qd);
  const MatrixXd H = data.H;
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(H);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);

  auto kinetic = [&](const VectorXd& qq, const VectorXd& vv) {
    ComputeMassMatrix(model, d, qq);
    return 0.5 * vv.dot(d.H * vv);
  };
  auto potential = [&](const VectorXd& qq) {
    ComputeMassMatrix(model, d, qq);  // fills the base-frame COMs in d.com
    double v = 0.0;
    for (int i = 0; i < n; ++i) v -= model.mass[static_cast<size_t>(i)] *
                                     model.gravity.dot(d.com[static_cast<size_t>(i)]);
    return v;
  };
  auto position = [&](const VectorXd& qq) {
    ComputeKinematics(model, d, ee, qq);
    return Vector3d(d.p);
  };
  const double h = 1e-5;
  // H from the kinetic energy's Hessian in qd (exact for a quadratic: use h = 1).
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const VectorXd ei = VectorXd::Unit(n, i), ej = VectorXd::Unit(n, j);
      const double hij = kinetic(q, ei + ej) - kinetic(q, ei) - kinetic(q, ej);
      EXPECT_NEAR(H(i, j), hij, 1e-12) << i << "," << j;
    }
  }
  // g = dV/dq; c = d/dt(dT/dqd) - dT/dq at qdd = 0, i.e. Hdot qd - dT/dq.
  for (int i = 0; i < n; ++i) {
    const VectorXd ei = VectorXd::Unit(n, i);
    const double gi = (potential(q + h * ei) - potential(q - h * ei)) / (2 * h);
    EXPECT_NEAR(data.g[i], gi, 1e-7) << i;
    const double dTdq = (kinetic(q + h * ei, qd) - kinetic(q - h * ei, qd)) / (2 * h);
    ComputeMassMatrix(model, d, q + h * qd);
    const VectorXd Hp_qd = d.H * qd;
    ComputeMassMatrix(model, d, q - h * qd);
    const VectorXd Hm_qd = d.H * qd;
    const double hdot_qd = (Hp_qd[i] - Hm_qd[i]) / (2 * h);
    EXPECT_NEAR(data.c[i], hdot_qd - dTdq, 1e-7) << i;
  }
  // J and Jdot*qd.
  for (int i = 0; i < n; ++i) {
    const VectorXd ei = VectorXd::Unit(n, i);
    const Vector3d fd = (position(q + h * ei) - position(q - h * ei)) / (2 * h);
    EXPECT_LT((fd - data.J.col(i)).norm(), 1e-8) << i;
  }
  const double h2 = 1e-4;
  const Vector3d acc =
      (position(q + h2 * qd) - 2 * position(q) + position(q - h2 * qd)) / (h2 * h2);
  EXPECT_LT((acc - data.Jdot_qd).norm(), 1e-5);
  // Inverse dynamics agrees with H, c, g.
  VectorXd qdd(n), tau(n);
  for (int i = 0; i < n; ++i) qdd[i] = u(rng);
  InverseDynamics(model, d, q, qd, qdd, tau);
  EXPECT_LT((tau - (H * qdd + data.c + data.g)).norm(), 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomChainTest, ::testing::Range(0, 8));

TEST(UrdfErrors, MissingFile) {
  try {
    LoadUrdfFile("/nonexistent/dir/robot.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_TRUE(Contains(e.what(), "cannot open URDF file \"/nonexistent/dir/robot.urdf\""))
        << e.what();
  }
}

TEST(UrdfErrors, MalformedXmlIsAnErrorAndPrintsNothing) {
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const std::string err = ErrorOf("<robot name=\"x\"><link name=\"a\"></robot");
  const std::string printed_err = testing::internal::GetCapturedStderr();
  const std::string printed_out = testing::internal::GetCapturedStdout();
  EXPECT_TRUE(Contains(err, "could not parse URDF")) << err;
  EXPECT_EQ(printed_err, "");
  EXPECT_EQ(printed_out, "");
  EXPECT_TRUE(Contains(ErrorOf(""), "could not parse URDF"));
  EXPECT_TRUE(Contains(ErrorOf("not xml at all"), "could not parse URDF"));
}

TEST(UrdfErrors, MalformedFileNamesThePath) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("lvi_urdf_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "bad.urdf").string();
  {
    std::ofstream f(path);
    f << "<robot name=\"x\"><link name=\"a\">";
  }
  try {
    LoadUrdfFile(path);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_TRUE(Contains(e.what(), path)) << e.what();
    EXPECT_TRUE(Contains(e.what(), "could not parse URDF")) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(UrdfErrors, BranchingTree) {
  const std::string xml =
      Robot(Link("l1", 1, 0.1, 0.01) + Link("a", 1, 0.1, 0.01) + Link("b", 1, 0.1, 0.01) +
            Joint("j1", "revolute", "base", "l1", 0) + Joint("ja", "revolute", "l1", "a", 0.5) +
            Joint("jb", "revolute", "l1", "b", 0.5));
  const std::string err = ErrorOf(xml);
  EXPECT_TRUE(Contains(err, "branching tree")) << err;
  EXPECT_TRUE(Contains(err, "ja") && Contains(err, "jb")) << err;
  // Branching hidden behind a fixed joint is still branching.
  const std::string xml2 =
      Robot(Link("l1", 1, 0.1, 0.01) + Link("f", 0, 0, 0) + Link("a", 1, 0.1, 0.01) +
            Link("b", 1, 0.1, 0.01) + Joint("j1", "revolute", "base", "l1", 0) +
            Joint("ja", "revolute", "l1", "a", 0.5) + Joint("jf", "fixed", "l1", "f", 0.1) +
            Joint("jb", "revolute", "f", "b", 0.5));
  EXPECT_TRUE(Contains(ErrorOf(xml2), "branching tree")) << ErrorOf(xml2);
}

// urdfdom accepts a joint whose child is its own parent; the loader must not follow the loop
// (found by fuzz_urdf as a timeout: the loader never returned).
TEST(UrdfErrors, CycleIsAnErrorNotAHang) {
  const std::string moving =
      Robot(Link("l1", 1, 0.1, 0.01) + Joint("j1", "revolute", "base", "l1", 0) +
            Joint("j2", "continuous", "l1", "l1", 1.0));
  const std::string err = ErrorOf(moving);
  EXPECT_TRUE(Contains(err, "link l1 is reached twice (a cycle)")) << err;
  const std::string fixed =
      Robot(Link("l1", 1, 0.1, 0.01) + Joint("j1", "revolute", "base", "l1", 0) +
            Joint("jf", "fixed", "l1", "l1", 1.0));
  EXPECT_TRUE(Contains(ErrorOf(fixed), "reached twice (a cycle)")) << ErrorOf(fixed);
}

TEST(UrdfErrors, UnsupportedJointType) {
  const std::string xml =
      Robot(Link("l1", 1, 0.1, 0.01) +
            "<joint name=\"slide\" type=\"floating\"><parent link=\"base\"/><child "
            "link=\"l1\"/></joint>");
  const std::string err = ErrorOf(xml);
  EXPECT_TRUE(Contains(err, "joint slide: unsupported joint type \"floating\"")) << err;
}

TEST(UrdfErrors, NoMovingJoints) {
  const std::string err = ErrorOf(Robot(""));
  EXPECT_TRUE(Contains(err, "expected at least one revolute, continuous or prismatic joint")) << err;
}

TEST(UrdfErrors, BadExtras) {
  const std::string base = Link("l1", 1, 0.1, 0.01);
  auto with = [&](const std::string& joint_extra, const std::string& tail) {
    return Robot(base + Joint("j1", "revolute", "base", "l1", 0, joint_extra) + tail);
  };
  EXPECT_TRUE(Contains(ErrorOf(with("<lvictl:limits acceleration=\"fast\"/>", "")),
                       "expected a finite number for acceleration, got \"fast\""))
      << ErrorOf(with("<lvictl:limits acceleration=\"fast\"/>", ""));
  EXPECT_TRUE(Contains(ErrorOf(with("<lvictl:limits acceleration=\"-1\"/>", "")),
                       "expected acceleration > 0"));
  const std::string t_unknown =
      "<transmission name=\"t9\"><joint name=\"nope\"/><actuator name=\"m\">"
      "<drake:rotor_inertia value=\"1\"/></actuator></transmission>";
  EXPECT_TRUE(Contains(ErrorOf(with("", t_unknown)), "transmission t9: names joint \"nope\""))
      << ErrorOf(with("", t_unknown));
  const std::string t_neg =
      "<transmission name=\"t1\"><joint name=\"j1\"/><actuator name=\"m\">"
      "<drake:rotor_inertia value=\"-1\"/></actuator></transmission>";
  EXPECT_TRUE(Contains(ErrorOf(with("", t_neg)), "expected rotor_inertia >= 0"));
  // mechanicalReduction is the fallback gear ratio.
  const std::string t_mech =
      "<transmission name=\"t1\"><joint name=\"j1\"/><actuator name=\"m\">"
      "<mechanicalReduction>5</mechanicalReduction><drake:rotor_inertia value=\"0.01\"/>"
      "</actuator></transmission>";
  const Model m = LoadUrdfString(with("", t_mech));
  EXPECT_NEAR(m.armature[0], 0.25, 1e-15);
}

// A <mimic> joint is refused with a line that says why (it is not an independent joint).
TEST(UrdfErrors, MimicJointIsRefused) {
  const std::string xml =
      Robot(Link("l1", 1, 0.1, 0.01) + Link("l2", 1, 0.1, 0.01) +
            Joint("j1", "revolute", "base", "l1", 0) +
            Joint("j2", "revolute", "l1", "l2", 0.5, "<mimic joint=\"j1\" multiplier=\"2\"/>"));
  const std::string err = ErrorOf(xml);
  EXPECT_TRUE(Contains(err, "joint j2: <mimic> joints are not supported")) << err;
  EXPECT_TRUE(Contains(err, "driven by joint j1")) << err;
}

// A moving side branch (a second moving chain: here a prismatic finger beside the tip joint,
// behind a fixed joint) is refused; the same finger as a fixed joint is a frame.
TEST(UrdfErrors, MovingSideBranchIsRefusedAndFixedOneIsAFrame) {
  auto arm = [](const std::string& finger_type) {
    return Robot(Link("l1", 1, 0.1, 0.01) + Link("l2", 1, 0.1, 0.01) + Link("hand", 0.5, 0.05, 0.01) +
                 Link("finger", 0.1, 0.02, 0.001) + Joint("j1", "revolute", "base", "l1", 0) +
                 Joint("hand_joint", "fixed", "l1", "hand", 0.3) +
                 Joint("j2", "revolute", "l1", "l2", 0.5) +
                 Joint("finger_joint", finger_type, "hand", "finger", 0.1));
  };
  const std::string err = ErrorOf(arm("prismatic"));
  EXPECT_TRUE(Contains(err, "branching tree")) << err;
  EXPECT_TRUE(Contains(err, "second moving chain")) << err;
  const Model m = LoadUrdfString(arm("fixed"));
  EXPECT_EQ(m.nq, 2);
  EXPECT_EQ(m.frames[static_cast<size_t>(m.FrameId("finger"))].link, 0);
  EXPECT_NEAR(m.mass[0], 1.6, 1e-15);  // l1 + hand + finger lumped
}

// A <transmission> on a joint that does not move is ignored with a note; on a joint the URDF
// does not have it is still an error.
TEST(UrdfNotes, TransmissionOnFixedJointIsIgnoredWithANote) {
  const std::string t_fixed =
      "<transmission name=\"t_tip\"><joint name=\"tip_joint\"/><actuator name=\"m\">"
      "<drake:rotor_inertia value=\"1\"/></actuator></transmission>";
  const Model plain = LoadUrdfString(PlanarTwoLink());
  std::string xml = PlanarTwoLink();
  xml.insert(xml.find("</robot>"), t_fixed);
  const Model m = LoadUrdfString(xml);
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_EQ(m.notes[0], "transmission t_tip on joint tip_joint ignored: the joint does not move (fixed)");
  EXPECT_TRUE(plain.notes.empty());
  EXPECT_EQ(m.armature, plain.armature);
}

// Fixed joints anywhere in the chain: a revolute-fixed-prismatic-fixed-revolute chain loads as
// 3 joints with the fixed links' placements folded into the next joint's.
TEST(UrdfFixed, FixedJointsBetweenMovingJoints) {
  const std::string xml =
      Robot(Link("l1", 1, 0.1, 0.01) + Link("m1", 0.2, 0.05, 0.01) + Link("l2", 1, 0.1, 0.01) +
            Link("m2", 0.2, 0.05, 0.01) + Link("l3", 1, 0.1, 0.01) +
            Joint("j1", "revolute", "base", "l1", 0) + Joint("f1", "fixed", "l1", "m1", 0.3) +
            Joint("j2", "prismatic", "m1", "l2", 0.2) + Joint("f2", "fixed", "l2", "m2", 0.1) +
            Joint("j3", "revolute", "m2", "l3", 0.4));
  const Model m = LoadUrdfString(xml);
  ASSERT_EQ(m.nq, 3);
  EXPECT_EQ(m.joint_type[1], JointType::kPrismatic);
  EXPECT_NEAR(m.joint_placement[1].translation().x(), 0.5, 1e-15);
  EXPECT_NEAR(m.joint_placement[2].translation().x(), 0.5, 1e-15);
  EXPECT_EQ(m.frames[static_cast<size_t>(m.FrameId("m2"))].link, 1);
}

TEST(UrdfErrors, UnknownFrame) {
  const Model model = LoadUrdfString(PlanarTwoLink());
  try {
    model.FrameId("flange");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), "unknown frame \"flange\"; expected one of: base, l1, l2, tip");
  }
}

TEST(UrdfErrors, WrongLengthOnOtherModel) {
  const Model model = LoadUrdfString(PlanarTwoLink());
  Data data(model);
  try {
    ComputeAll(model, data, 0, VectorXd::Zero(3), VectorXd::Zero(2));
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(), "expected 2 joint positions, got 3");
  }
}

}  // namespace
}  // namespace lvi::model

namespace lvi::model {
namespace {

// Damaged descriptions either load or throw ModelError: never crash, abort or print.
TEST(UrdfRobustness, TruncatedAndMutatedPumaNeverCrash) {
  std::ifstream f(LVI_DEFAULT_URDF);
  std::ostringstream ss;
  ss << f.rdbuf();
  const std::string good = ss.str();
  ASSERT_GT(good.size(), 1000u);
  std::mt19937 rng(31337);
  int loaded = 0, rejected = 0;
  testing::internal::CaptureStderr();
  for (int trial = 0; trial < 300; ++trial) {
    std::string xml = good;
    std::uniform_int_distribution<std::size_t> pos(0, xml.size() - 1);
    switch (trial % 3) {
      case 0: xml.resize(pos(rng)); break;                       // truncated
      case 1: xml.erase(pos(rng), 1 + pos(rng) % 40); break;     // a chunk removed
      default: xml[pos(rng)] = "<>\"=/ x0-"[trial % 9]; break;  // one character changed
    }
    try {
      const Model m = LoadUrdfString(xml);
      Data d(m);
      ++loaded;
    } catch (const ModelError&) {
      ++rejected;
    }
  }
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(loaded + rejected, 300);
  EXPECT_GT(rejected, 50);
  EXPECT_EQ(printed, "");
}

TEST(UrdfRobustness, InconsistentHandBuiltModelIsRejectedByData) {
  Model m = LoadUrdfString(PlanarTwoLink());
  m.mass.pop_back();
  try {
    Data d(m);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(), "inconsistent Model: expected 2 entries in mass, got 1");
  }
}

}  // namespace
}  // namespace lvi::model
