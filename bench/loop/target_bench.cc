// Issue 22: what a streamed target costs on the tick. Per-operation times with the monotonic
// clock (counters p50_us / p99_us / max_us over every operation of a repetition):
//   BM_TargetReceive      ControllerNode::OnTargetBytes on a signed task_target_t (the MAC, the
//                         layout check, the decode, the session check, Controller::SubmitTarget);
//   BM_TargetPlan         TargetPlanner::Plan in mid-move plus the reference evaluation (what
//                         the tick after the message adds: Controller::Step plans there);
//   BM_TargetPlanPose     the same for a pose task with a rotation in every target (mid-turn);
//   BM_StepMoving         the peer: one Controller::Step on scenarios/panda_targets.toml (the
//                         state held at q0, so the numbers are a tick's order of size only).
// Run: build/bench/loop/bench_targets --benchmark_repetitions=5
#include <algorithm>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/clock/clock.h"
#include "controller/control/controller.h"
#include "controller/lcm/controller_node.h"
#include "lvi/channels.h"
#include "lvi/task_target_t.hpp"

namespace {

using namespace lvi::control;

constexpr int kOps = 4000;

double NowUs() { return 1e-3 * static_cast<double>(lvi::clock::MonotonicNs()); }

void Report(benchmark::State& state, std::vector<double>& us) {
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[static_cast<size_t>(0.99 * static_cast<double>(us.size()))];
  state.counters["max_us"] = us.back();
}

lvi::wire::Key BenchKey() {
  lvi::wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(i + 1);
  return k;
}

Scenario TargetsScenario() { return LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml"); }

void BM_TargetReceive(benchmark::State& state) {
  const Scenario s = TargetsScenario();
  Controller ctl(s);
  NodeOptions o;
  o.session_id = 99;
  o.auth = lvi::wire::Authenticator(BenchKey());
  ControllerNode node(ctl, o);
  // Signed messages with increasing seq, made before the timing.
  std::vector<std::vector<uint8_t>> bytes;
  int64_t seq = 0;
  std::vector<double> us(kOps);
  for (auto _ : state) {
    state.PauseTiming();
    bytes.assign(kOps, {});
    for (int k = 0; k < kOps; ++k) {
      lvi::task_target_t m{};
      m.seq = ++seq;
      m.session_id = 99;
      m.frame = s.frame;
      m.position[0] = 0.35;
      m.position[1] = 0.01 * (k % 7);
      m.position[2] = 0.45;
      o.auth.EncodeSigned(lvi::kTargetChannel, m, bytes[static_cast<size_t>(k)]);
    }
    state.ResumeTiming();
    for (int k = 0; k < kOps; ++k) {
      const auto& b = bytes[static_cast<size_t>(k)];
      const double t0 = NowUs();
      const TargetEvent e = node.OnTargetBytes(b.data(), static_cast<int>(b.size()));
      us[static_cast<size_t>(k)] = NowUs() - t0;
      if (e != TargetEvent::kAccepted) state.SkipWithError("a target was not accepted");
    }
  }
  Report(state, us);
}
BENCHMARK(BM_TargetReceive)->Unit(benchmark::kMillisecond)->Iterations(5);

// The planner's share of the tick that takes a new target: TargetPlanner::Plan from a moving
// reference (a replan in mid-move, the dearer case: the stop quintic is built) and the
// reference evaluation At that the tick then makes.
void BM_TargetPlan(benchmark::State& state) {
  TargetDefaults d;
  d.max_speed = 0.15;
  d.max_acceleration = 0.5;
  TargetPlanner p(Eigen::Vector3d(0.3, 0.0, 0.5), d);
  Target g;
  g.seq = 1;
  g.position = Eigen::Vector3d(0.45, 0.1, 0.4);
  p.Plan(g, 0.0, Eigen::Vector3d(0.3, 0.0, 0.5), Eigen::Vector3d::Zero());
  std::vector<double> us(kOps);
  TaskReference ref;
  double t = 0.3;
  for (auto _ : state) {
    for (int k = 0; k < kOps; ++k) {
      p.At(t, ref);  // where the reference is: the new plan starts there
      g.seq += 1;
      g.position.y() = 0.1 - 1e-3 * (k % 13);
      const double t0 = NowUs();
      p.Plan(g, t, ref.r, ref.rd);
      p.At(t + 0.001, ref);
      benchmark::DoNotOptimize(ref.r.data());
      us[static_cast<size_t>(k)] = NowUs() - t0;
      t += 0.001;
    }
  }
  Report(state, us);
}
BENCHMARK(BM_TargetPlan)->Unit(benchmark::kMillisecond)->Iterations(5);

// The same for a pose task with a rotation in every target, replanned in mid-move and mid-turn
// (position and orientation plans, the SO(3) evaluation with its analytic w, wd).
void BM_TargetPlanPose(benchmark::State& state) {
  TargetDefaults d;
  d.max_speed = 0.15;
  d.max_acceleration = 0.5;
  const Eigen::Matrix3d R0 = ExpSO3(Eigen::Vector3d(3.14159, 0.0, 0.0));
  TargetPlanner p(Eigen::Vector3d(0.3, 0.0, 0.5), R0, d, TaskType::kPose);
  Target g;
  g.seq = 1;
  g.position = Eigen::Vector3d(0.45, 0.1, 0.4);
  g.has_rotation = true;
  g.rotation = LogSO3(ExpSO3(Eigen::Vector3d(0.0, 0.0, 0.8)) * R0);
  FrameState m;
  m.p = Eigen::Vector3d(0.3, 0.0, 0.5);
  m.R = R0;
  p.Plan(g, 0.0, m);
  std::vector<double> us(kOps);
  TaskReference ref;
  OrientationReference rot;
  double t = 0.3;
  for (auto _ : state) {
    for (int k = 0; k < kOps; ++k) {
      p.At(t, ref, rot);  // where the reference is: the new plan starts there
      m.p = ref.r;
      m.v = ref.rd;
      m.R = rot.R;
      m.w = rot.w;
      g.seq += 1;
      g.position.y() = 0.1 - 1e-3 * (k % 13);
      g.rotation = LogSO3(ExpSO3(Eigen::Vector3d(0.0, 0.01 * (k % 7), 0.8)) * R0);
      const double t0 = NowUs();
      p.Plan(g, t, m);
      p.At(t + 0.001, ref, rot);
      benchmark::DoNotOptimize(ref.r.data());
      benchmark::DoNotOptimize(rot.R.data());
      us[static_cast<size_t>(k)] = NowUs() - t0;
      t += 0.001;
    }
  }
  Report(state, us);
}
BENCHMARK(BM_TargetPlanPose)->Unit(benchmark::kMillisecond)->Iterations(5);

// The peer in the same run: one whole Controller::Step on the targets scenario (a moving target),
// so that the two costs above can be read as a fraction of a tick.
void BM_StepMoving(benchmark::State& state) {
  const Scenario s = TargetsScenario();
  Controller ctl(s);
  const int n = ctl.num_joints();
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
  st.qd = Eigen::VectorXd::Zero(n);
  Target g;
  g.seq = 1;
  g.position = Eigen::Vector3d(0.35, 0.02, 0.45);
  ctl.SubmitTarget(g, s.frame.c_str());
  std::vector<double> us(kOps);
  for (auto _ : state) {
    ctl.Reset();
    for (int k = 0; k < kOps; ++k) {
      const double t0 = NowUs();
      benchmark::DoNotOptimize(ctl.Step(st, 0.001 * k).tau.data());
      us[static_cast<size_t>(k)] = NowUs() - t0;
    }
  }
  Report(state, us);
}
BENCHMARK(BM_StepMoving)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
