// One full ComputeAll (H, c, g, p, J, Jdot*qd) for the PUMA560 at varying states.
// Run: bench_model --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "model/arm_model.h"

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
  Eigen::VectorXd tau(6);
  RunOverStates(state, [&tau](const Model& m, Data& d, int, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd) {
    lvi::model::InverseDynamics(m, d, q, qd, qd, tau);
    benchmark::DoNotOptimize(tau.data());
  });
}
BENCHMARK(BM_InverseDynamics)->Arg(0);

void BM_ForwardDynamics(benchmark::State& state) {
  Eigen::VectorXd qdd(6);
  RunOverStates(state, [&qdd](const Model& m, Data& d, int, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd) {
    lvi::model::ForwardDynamics(m, d, q, qd, qd, qdd);
    benchmark::DoNotOptimize(qdd.data());
  });
}
BENCHMARK(BM_ForwardDynamics)->Arg(0);

}  // namespace

BENCHMARK_MAIN();
