// Per-tick evaluations allocate nothing once Data exists: the malloc-level counter of
// tests/common/malloc_counter.cc (every malloc-family call and operator new of the process, Eigen's
// heap calls inside lvi_model included) around the calls.
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "model/arm_model.h"
#include "tests/common/no_heap.h"

namespace {
void* volatile g_sink = nullptr;
}  // namespace

namespace lvi::model {
namespace {

TEST(ArmModelNoMalloc, PerTickCallsDoNotAllocate) {
  const Model model = LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  const int frame = model.FrameId("tool0");
  Eigen::VectorXd q(6), qd(6), qdd(6), tau(6), out(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  qd << 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
  qdd << 0.1, 0.2, 0.3, -0.1, -0.2, -0.3;
  tau << 1, 2, 3, 0.1, 0.2, 0.3;

  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 3; ++k) {
      ComputeAll(model, data, frame, q, qd);
      ComputeKinematics(model, data, frame, q);
      ComputeDynamics(model, data, q, qd);
      ComputeMassMatrix(model, data, q);
      ComputeGravity(model, data, q);
      InverseDynamics(model, data, q, qd, qdd, out);
      ForwardDynamics(model, data, q, qd, tau, out);
      (void)FramePose(model, data, frame, q);
      q[0] += 0.01;
    }
  });
  EXPECT_EQ(h.allocs, 0);
  EXPECT_EQ(h.frees, 0);
}

// The Panda's pose terms (ComputeAll with R, J_pose, Jdot_qd_pose for the TCP, and the closed-form
// dJ_pose/dt, the closed-form dH/dt) allocate nothing either.
TEST(ArmModelNoMalloc, PandaPoseTermsDoNotAllocate) {
  const Model model = LoadUrdfFile(LVI_SOURCE_DIR "/models/panda/panda.urdf");
  Data data(model);
  const int frame = model.FrameId("panda_hand_tcp");
  Eigen::VectorXd q(7), qd(7);
  q << 0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4;
  qd << 0.3, -0.2, 0.4, 0.5, -0.6, 0.7, 0.1;
  Eigen::MatrixXd Jdot(6, 7), Hdot(7, 7);
  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 3; ++k) {
      ComputeAll(model, data, frame, q, qd);
      PoseJacobianDerivative(model, data, frame, qd, Jdot);
      MassMatrixDerivative(model, data, qd, Hdot);
      ComputeKinematics(model, data, frame, q);
      q[0] += 0.01;
    }
  });
  EXPECT_EQ(h.allocs, 0);
  EXPECT_EQ(h.frees, 0);
}

// The prismatic code paths (the UR5 on a rail: joint 1 prismatic) allocate nothing either.
TEST(ArmModelNoMalloc, PrismaticJointDoesNotAllocate) {
  const Model model = LoadUrdfFile(LVI_SOURCE_DIR "/models/ur5/ur5_rail.urdf");
  ASSERT_EQ(model.joint_type[0], JointType::kPrismatic);
  Data data(model);
  const int frame = model.FrameId("tool0");
  Eigen::VectorXd q(7), qd(7), qdd(7), tau(7), out(7);
  q << 0.1, 0.1, -1.5, 1.5, -1.5, -1.5, 0.2;
  qd << 0.2, 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
  qdd << 0.3, 0.1, 0.2, 0.3, -0.1, -0.2, -0.3;
  tau << 20, 1, 2, 3, 0.1, 0.2, 0.3;
  Eigen::MatrixXd Jdot(6, 7);
  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 3; ++k) {
      ComputeAll(model, data, frame, q, qd);
      PoseJacobianDerivative(model, data, frame, qd, Jdot);
      ComputeKinematics(model, data, frame, q);
      ComputeDynamics(model, data, q, qd);
      ComputeMassMatrix(model, data, q);
      ComputeGravity(model, data, q);
      InverseDynamics(model, data, q, qd, qdd, out);
      ForwardDynamics(model, data, q, qd, tau, out);
      (void)FramePose(model, data, frame, q);
      q[0] += 0.01;
    }
  });
  EXPECT_EQ(h.allocs, 0);
  EXPECT_EQ(h.frees, 0);
}

// The counter itself works in this binary: an Eigen heap allocation (malloc, not operator new)
// is counted, and so is operator new.
TEST(ArmModelNoMalloc, EigenAllocationIsCounted) {
  const test::HeapUse h = test::NoHeap([] {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(50);
    g_sink = v.data();  // escaped (volatile): the allocation cannot be elided
  });
  EXPECT_EQ(h.allocs, 1);
  EXPECT_EQ(h.frees, 1);
}

TEST(ArmModelNoMalloc, NewCounterIsActive) {
  ASSERT_TRUE(test::MallocIsInterposed());
  const test::HeapUse h = test::NoHeap([] {
    auto* v = new std::vector<int>(3);  // the vector and its buffer, both escaped (volatile)
    g_sink = v;
    g_sink = v->data();
    delete v;
  });
  EXPECT_EQ(h.allocs, 2);
  EXPECT_EQ(h.frees, 2);
}

// A wrongly-sized output is the one place a call may allocate (it resizes), inside the library:
// the counter sees it.
TEST(ArmModelNoMalloc, ResizingOutputIsCaught) {
  const Model model = LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), tau;
  const test::HeapUse h = test::NoHeap([&] { InverseDynamics(model, data, q, q, q, tau); });
  EXPECT_GE(h.allocs, 1);
  EXPECT_EQ(tau.size(), 6);
}

}  // namespace
}  // namespace lvi::model
