// dH/dt along qd in closed form (model::MassMatrixDerivative) and the exact derivative terms
// of the velocity-level schemes (qp::DirectionalDerivatives: Hdot, Jdot), on the PUMA560 and
// the Panda (and the UR5 on its prismatic rail), against oracles independent of the code under test:
//   - central differences of the model's own H(q) and J(q) along qd (CRBA / kinematics, a
//     different code path from the spatial-inertia recursion), step 1e-5 s: truncation
//     O(h^2 |d3H|) and rounding O(eps |H| / h), both far below the bound 1e-7 (1 + max|H|);
//   - the energy identity qd' c = 1/2 qd' Hdot qd with c from RNEA (no difference at all);
//   - Jdot qd against RNEA's Jdot_qd (ComputeAll).
#include "model/arm_model.h"

#include <random>
#include <string>

#include <gtest/gtest.h>

#include "qp/schemes.h"

namespace lvi::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Arm {
  std::string urdf;
  std::string frame;
  std::string name;
};

class MassMatrixDerivativeTest : public ::testing::TestWithParam<Arm> {
 protected:
  MassMatrixDerivativeTest() : model_(LoadUrdfFile(GetParam().urdf)), data_(model_) {}
  VectorXd Random(std::mt19937& rng, double lo, double hi, bool in_limits) const {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    VectorXd v(model_.nq);
    for (int i = 0; i < model_.nq; ++i) {
      double a = lo, b = hi;
      if (in_limits) {
        a = std::max(model_.q_min[i], lo);
        b = std::min(model_.q_max[i], hi);
      }
      v[i] = a + (b - a) * u(rng);
    }
    return v;
  }
  MatrixXd H(const VectorXd& q) {
    ComputeMassMatrix(model_, data_, q);
    return data_.H;
  }
  MatrixXd J(int frame, const VectorXd& q) {
    ComputeKinematics(model_, data_, frame, q);
    return data_.J;
  }
  Model model_;
  Data data_;
};

TEST_P(MassMatrixDerivativeTest, HdotMatchesFiniteDifferencesAndTheEnergyIdentity) {
  std::mt19937 rng(2026);
  const int frame = model_.FrameId(GetParam().frame);
  const double h = 1e-5;
  double worst = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const VectorXd q = Random(rng, -3.0, 3.0, true), qd = Random(rng, -2.0, 2.0, false);
    const MatrixXd fd = (H(q + h * qd) - H(q - h * qd)) / (2 * h);
    ComputeAll(model_, data_, frame, q, qd);
    MatrixXd Hdot;
    MassMatrixDerivative(model_, data_, qd, Hdot);
    const double scale = 1.0 + data_.H.cwiseAbs().maxCoeff();
    const double err = (Hdot - fd).cwiseAbs().maxCoeff();
    worst = std::max(worst, err / scale);
    EXPECT_LE(err, 1e-7 * scale) << "trial " << trial << "\nHdot\n" << Hdot << "\nfd\n" << fd;
    EXPECT_GT(fd.cwiseAbs().maxCoeff(), 1e-3);  // the test sees a moving H
    EXPECT_LE((Hdot - Hdot.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    // qd' c = 1/2 qd' Hdot qd (c from RNEA: skew-symmetry of Hdot - 2C along qd).
    EXPECT_NEAR(qd.dot(data_.c), 0.5 * qd.dot(Hdot * qd), 1e-10 * scale * qd.squaredNorm());
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST_P(MassMatrixDerivativeTest, DirectionalDerivativesAreExact) {
  std::mt19937 rng(2027);
  const int frame = model_.FrameId(GetParam().frame);
  const double h = 1e-5;
  Data scratch(model_);
  MatrixXd jdot_pose(6, model_.nq), Hdot(model_.nq, model_.nq), Jdot(3, model_.nq);
  for (int trial = 0; trial < 40; ++trial) {
    const VectorXd q = Random(rng, -3.0, 3.0, true), qd = Random(rng, -2.0, 2.0, false);
    qp::DirectionalDerivatives(model_, scratch, frame, q, qd, jdot_pose, Hdot, Jdot);
    const MatrixXd fdH = (H(q + h * qd) - H(q - h * qd)) / (2 * h);
    const MatrixXd fdJ = (J(frame, q + h * qd) - J(frame, q - h * qd)) / (2 * h);
    const double scale = 1.0 + H(q).cwiseAbs().maxCoeff();
    EXPECT_LE((Hdot - fdH).cwiseAbs().maxCoeff(), 1e-7 * scale) << "trial " << trial;
    EXPECT_LE((Jdot - fdJ).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
    // Hdot qd and Jdot qd, the products the schemes' xdot uses.
    EXPECT_LE((Hdot * qd - fdH * qd).cwiseAbs().maxCoeff(), 1e-7 * scale * qd.norm());
    ComputeAll(model_, data_, frame, q, qd);
    EXPECT_LE((Jdot * qd - data_.Jdot_qd).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + qd.squaredNorm()));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Arms, MassMatrixDerivativeTest,
    ::testing::Values(Arm{LVI_DEFAULT_URDF, "tool0", "Puma560"},
                      Arm{LVI_SOURCE_DIR "/models/panda/panda.urdf", "panda_hand_tcp", "Panda"},
                      // A prismatic joint (the rail): S = [0; z] in the recursion.
                      Arm{LVI_SOURCE_DIR "/models/ur5/ur5_rail.urdf", "tool0", "Ur5Rail"}),
    [](const ::testing::TestParamInfo<Arm>& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace lvi::model
