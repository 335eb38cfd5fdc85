// One full ComputeAll (H, c, g, p, J, Jdot*qd, R, J_pose, Jdot*qd pose) for the PUMA560 and the
// Panda at varying states; with Pinocchio found at configure time (bench/model/setup_pinocchio.sh)
// also Pinocchio's computeAllTerms on the same Panda model, in the same run.
// Run: bench_model --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "model/arm_model.h"

#ifdef LVI_HAVE_PINOCCHIO
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#endif

namespace {

using lvi::model::Data;
using lvi::model::Model;

struct States {
  std::vector<Eigen::VectorXd> q, qd;
};

States MakeStates(const Model& model, int count) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  States s;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd q(model.nq), qd(model.nq);
    for (int i = 0; i < model.nq; ++i) {
      q[i] = model.q_min[i] + (model.q_max[i] - model.q_min[i]) * u(rng);
      qd[i] = model.qd_max[i] * (2.0 * u(rng) - 1.0);
    }
    s.q.push_back(q);
    s.qd.push_back(qd);
  }
  return s;
}

template <typename F>
void RunOverStates(benchmark::State& state, F&& f) {
  const Model model = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  const States s = MakeStates(model, 256);
  const int frame = model.FrameId(state.range(0) == 0 ? "wrist_center" : "tool0");
  std::size_t k = 0;
  for (auto _ : state) {
    f(model, data, frame, s.q[k], s.qd[k]);
    benchmark::DoNotOptimize(data.H.data());
    benchmark::DoNotOptimize(data.c.data());
    benchmark::DoNotOptimize(data.g.data());
    benchmark::DoNotOptimize(data.J.data());
    benchmark::DoNotOptimize(data.p.data());
    benchmark::DoNotOptimize(data.Jdot_qd.data());
    benchmark::ClobberMemory();
    k = (k + 1) & 255u;
  }
}

void BM_ComputeAll(benchmark::State& state) {
  RunOverStates(state, [](const Model& m, Data& d, int frame, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& qd) { lvi::model::ComputeAll(m, d, frame, q, qd); });
}
BENCHMARK(BM_ComputeAll)->Arg(0)->Arg(1)->ArgName("tool0");

// Each call timed on its own (steady_clock, about 20-40 ns of overhead included): per-call
// median and p99 as counters, so scheduling hiccups on a shared machine show up in p99.
void BM_ComputeAllPerCall(benchmark::State& state) {
  const Model model = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  const States s = MakeStates(model, 256);
  const int frame = model.FrameId("tool0");
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    lvi::model::ComputeAll(model, data, frame, s.q[k], s.qd[k]);
    benchmark::DoNotOptimize(data.H.data());
    benchmark::ClobberMemory();
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    k = (k + 1) & 255u;
  }
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[ns.size() / 2];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
}
BENCHMARK(BM_ComputeAllPerCall);

void BM_ComputeKinematics(benchmark::State& state) {
  RunOverStates(state, [](const Model& m, Data& d, int frame, const Eigen::VectorXd& q,
                          const Eigen::VectorXd&) { lvi::model::ComputeKinematics(m, d, frame, q); });
}
BENCHMARK(BM_ComputeKinematics)->Arg(0);

void BM_InverseDynamics(benchmark::State& state) {
  Eigen::VectorXd tau;  // sized (once) by the first call
  RunOverStates(state, [&tau](const Model& m, Data& d, int, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd) {
    lvi::model::InverseDynamics(m, d, q, qd, qd, tau);
    benchmark::DoNotOptimize(tau.data());
  });
}
BENCHMARK(BM_InverseDynamics)->Arg(0);

void BM_ForwardDynamics(benchmark::State& state) {
  Eigen::VectorXd qdd;  // sized (once) by the first call
  RunOverStates(state, [&qdd](const Model& m, Data& d, int, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd) {
    lvi::model::ForwardDynamics(m, d, q, qd, qd, qdd);
    benchmark::DoNotOptimize(qdd.data());
  });
}
BENCHMARK(BM_ForwardDynamics)->Arg(0);

// ---- The Panda (7 joints, TCP frame): the pose terms the controller uses per tick. ----

const char* const kPanda = LVI_SOURCE_DIR "/models/panda/panda.urdf";

void BM_PandaComputeAll(benchmark::State& state) {
  const Model model = lvi::model::LoadUrdfFile(kPanda);
  Data data(model);
  const States s = MakeStates(model, 256);
  const int frame = model.FrameId("panda_hand_tcp");
  std::size_t k = 0;
  for (auto _ : state) {
    lvi::model::ComputeAll(model, data, frame, s.q[k], s.qd[k]);
    benchmark::DoNotOptimize(data.H.data());
    benchmark::DoNotOptimize(data.c.data());
    benchmark::DoNotOptimize(data.g.data());
    benchmark::DoNotOptimize(data.J_pose.data());
    benchmark::DoNotOptimize(data.Jdot_qd_pose.data());
    benchmark::ClobberMemory();
    k = (k + 1) & 255u;
  }
}
BENCHMARK(BM_PandaComputeAll);

// Each call timed on its own (steady_clock): per-call median and p99 as counters.
template <typename F>
void PerCall(benchmark::State& state, F&& f) {
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    f(k);
    benchmark::ClobberMemory();
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    k = (k + 1) & 255u;
  }
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[ns.size() / 2];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
}

void BM_PandaComputeAllPerCall(benchmark::State& state) {
  const Model model = lvi::model::LoadUrdfFile(kPanda);
  Data data(model);
  const States s = MakeStates(model, 256);
  const int frame = model.FrameId("panda_hand_tcp");
  PerCall(state, [&](std::size_t k) {
    lvi::model::ComputeAll(model, data, frame, s.q[k], s.qd[k]);
    benchmark::DoNotOptimize(data.H.data());
  });
}
BENCHMARK(BM_PandaComputeAllPerCall);

#ifdef LVI_HAVE_PINOCCHIO
// The Panda as a Pinocchio model, built from the same parse of the same URDF (joint placements,
// axes, lumped body inertias, armature, the TCP frame): Pinocchio's own URDF reader links a
// second urdfdom (another major version) into this binary, so it is not used here;
// setup_pinocchio.sh checks that pin.buildModelFromUrdf gives the same H, nle and J_pose.
struct PinPanda {
  pinocchio::Model model;
  pinocchio::FrameIndex tcp = 0;
  Eigen::VectorXd zero;  // a = 0 for forwardKinematics, allocated once
};

PinPanda MakePinocchio(const Model& m, const std::string& frame_name) {
  PinPanda p;
  pinocchio::JointIndex parent = 0;
  for (int i = 0; i < m.nq; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const pinocchio::SE3 placement(m.joint_placement[k].linear(), m.joint_placement[k].translation());
    const Eigen::Vector3d& a = m.joint_axis[k];
    pinocchio::JointIndex id;
    if (a.isApprox(Eigen::Vector3d::UnitZ())) {
      id = p.model.addJoint(parent, pinocchio::JointModelRZ(), placement, m.joint_names[k]);
    } else {
      id = p.model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(a), placement,
                            m.joint_names[k]);
    }
    p.model.appendBodyToJoint(id, pinocchio::Inertia(m.mass[k], m.com[k], m.inertia_com[k]),
                              pinocchio::SE3::Identity());
    parent = id;
  }
  p.model.armature = m.armature;
  p.zero = Eigen::VectorXd::Zero(m.nq);
  const lvi::model::Frame& f = m.frames[static_cast<std::size_t>(m.FrameId(frame_name))];
  p.tcp = p.model.addFrame(pinocchio::Frame(
      frame_name, static_cast<pinocchio::JointIndex>(f.link + 1),
      pinocchio::SE3(f.placement.linear(), f.placement.translation()), pinocchio::OP_FRAME));
  return p;
}

// The two Pinocchio pipelines timed below, each leaving M (upper triangle), nle, the TCP's
// J_pose and classical acceleration in pd / J / a.
void PinocchioAllTerms(const PinPanda& p, pinocchio::Data& pd, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& v, Eigen::Matrix<double, 6, Eigen::Dynamic>& J,
                       Eigen::Matrix<double, 6, 1>& a) {
  pinocchio::computeAllTerms(p.model, pd, q, v);
  pinocchio::updateFramePlacement(p.model, pd, p.tcp);
  pinocchio::getFrameJacobian(p.model, pd, p.tcp, pinocchio::LOCAL_WORLD_ALIGNED, J);
  a = pinocchio::getFrameClassicalAcceleration(p.model, pd, p.tcp, pinocchio::LOCAL_WORLD_ALIGNED)
          .toVector();
}
// Only what the controller needs, Pinocchio's cheapest way: forwardKinematics with a = 0 (for
// the classical acceleration), CRBA, nonLinearEffects, the joint Jacobians, the TCP's terms.
void PinocchioMinimal(const PinPanda& p, pinocchio::Data& pd, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& v, Eigen::Matrix<double, 6, Eigen::Dynamic>& J,
                      Eigen::Matrix<double, 6, 1>& a) {
  pinocchio::forwardKinematics(p.model, pd, q, v, p.zero);
  pinocchio::crba(p.model, pd, q);
  pinocchio::nonLinearEffects(p.model, pd, q, v);
  pinocchio::computeJointJacobians(p.model, pd);
  pinocchio::updateFramePlacement(p.model, pd, p.tcp);
  pinocchio::getFrameJacobian(p.model, pd, p.tcp, pinocchio::LOCAL_WORLD_ALIGNED, J);
  a = pinocchio::getFrameClassicalAcceleration(p.model, pd, p.tcp, pinocchio::LOCAL_WORLD_ALIGNED)
          .toVector();
}

// Pinocchio's terms equal ours (else the comparison would time different work): checked once
// per pipeline before it is timed; exit 2 if not.
template <typename Pipeline>
void CheckSame(const Model& m, const PinPanda& p, const States& s, Pipeline&& run) {
  Data d(m);
  pinocchio::Data pd(p.model);
  const int frame = m.FrameId("panda_hand_tcp");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::MatrixXd::Zero(6, m.nq);
  Eigen::Matrix<double, 6, 1> a;
  for (std::size_t k = 0; k < 16; ++k) {
    lvi::model::ComputeAll(m, d, frame, s.q[k], s.qd[k]);
    run(p, pd, s.q[k], s.qd[k], J, a);
    Eigen::MatrixXd M = pd.M;
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    const double eH = (M - d.H).cwiseAbs().maxCoeff();
    const double ec = (pd.nle - d.c - d.g).cwiseAbs().maxCoeff();
    const double eJ = (J - d.J_pose).cwiseAbs().maxCoeff();
    const double ea = (a - d.Jdot_qd_pose).cwiseAbs().maxCoeff();
    if (!(eH < 1e-9 && ec < 1e-8 && eJ < 1e-12 && ea < 1e-8)) {
      std::fprintf(stderr, "bench_model: Pinocchio and lvi_model disagree: |dH| %g, |d(c+g)| %g, "
                           "|dJ_pose| %g, |dJdot qd| %g\n", eH, ec, eJ, ea);
      std::exit(2);
    }
  }
}

template <typename Pipeline>
void RunPinocchio(benchmark::State& state, Pipeline&& run, bool per_call) {
  const Model model = lvi::model::LoadUrdfFile(kPanda);
  const PinPanda p = MakePinocchio(model, "panda_hand_tcp");
  const States s = MakeStates(model, 256);
  CheckSame(model, p, s, run);
  pinocchio::Data pd(p.model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::MatrixXd::Zero(6, model.nq);
  Eigen::Matrix<double, 6, 1> a;
  auto one = [&](std::size_t k) {
    run(p, pd, s.q[k], s.qd[k], J, a);
    benchmark::DoNotOptimize(pd.M.data());
    benchmark::DoNotOptimize(pd.nle.data());
    benchmark::DoNotOptimize(J.data());
    benchmark::DoNotOptimize(a.data());
  };
  if (per_call) {
    PerCall(state, one);
    return;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    one(k);
    benchmark::ClobberMemory();
    k = (k + 1) & 255u;
  }
}

// computeAllTerms plus the TCP's frame terms. computeAllTerms also computes every joint's
// Jacobian, the CoM and its Jacobian, the energies and ccrba: more than the controller needs.
void BM_PinocchioComputeAllTerms(benchmark::State& state) { RunPinocchio(state, PinocchioAllTerms, false); }
BENCHMARK(BM_PinocchioComputeAllTerms);
void BM_PinocchioComputeAllTermsPerCall(benchmark::State& state) { RunPinocchio(state, PinocchioAllTerms, true); }
BENCHMARK(BM_PinocchioComputeAllTermsPerCall);
void BM_PinocchioMinimal(benchmark::State& state) { RunPinocchio(state, PinocchioMinimal, false); }
BENCHMARK(BM_PinocchioMinimal);
void BM_PinocchioMinimalPerCall(benchmark::State& state) { RunPinocchio(state, PinocchioMinimal, true); }
BENCHMARK(BM_PinocchioMinimalPerCall);
#endif

}  // namespace

BENCHMARK_MAIN();
