// One controller Step (model terms, scheme, solver, torque law, safety) per scheme, on the
// states of the paper's task: the closed loop with an exact RK4 integration of the model is
// recorded once per scheme, then Step is timed on those states in order (the solver's warm
// start sees what it sees in a run). Counters p50_us / p99_us / max_us are per-Step times
// measured with the monotonic clock over the whole task (10 500 ticks) in each repetition.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/clock/clock.h"
#include "controller/control/controller.h"
#include "model/arm_model.h"

namespace {

using lvi::control::Controller;
using lvi::control::JointState;
using lvi::control::Scenario;

double NowUs() { return 1e-3 * static_cast<double>(lvi::clock::MonotonicNs()); }

struct Recorded {
  std::vector<JointState> states;
  std::vector<double> times;
};

Recorded Record(const Scenario& s) {
  Controller ctl(s);
  const lvi::model::Model& m = ctl.model();
  lvi::model::Data d(m);
  const int n = m.nq;
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
  st.qd = Eigen::VectorXd::Zero(n);
  const double dt = 1.0 / s.rate_hz;
  const int steps = static_cast<int>(std::llround(s.total_time() / dt));
  Recorded r;
  Eigen::VectorXd k1q(n), k2q(n), k3q(n), k4q(n), k1v(n), k2v(n), k3v(n), k4v(n), qt(n), vt(n);
  for (int k = 0; k <= steps; ++k) {
    st.seq = k;
    st.t = k * dt;
    r.states.push_back(st);
    r.times.push_back(k * dt);
    const Eigen::VectorXd tau = ctl.Step(st, k * dt).tau;
    lvi::model::ForwardDynamics(m, d, st.q, st.qd, tau, k1v);
    k1q = st.qd;
    qt = st.q + 0.5 * dt * k1q; vt = st.qd + 0.5 * dt * k1v;
    lvi::model::ForwardDynamics(m, d, qt, vt, tau, k2v);
    k2q = vt;
    qt = st.q + 0.5 * dt * k2q; vt = st.qd + 0.5 * dt * k2v;
    lvi::model::ForwardDynamics(m, d, qt, vt, tau, k3v);
    k3q = vt;
    qt = st.q + dt * k3q; vt = st.qd + dt * k3v;
    lvi::model::ForwardDynamics(m, d, qt, vt, tau, k4v);
    k4q = vt;
    st.q += (dt / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    st.qd += (dt / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  return r;
}

void BM_ControllerStep(benchmark::State& bs, const std::string& scheme, const std::string& file) {
  Scenario s = lvi::control::LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
  s.scheme = scheme;
  const Recorded rec = Record(s);
  Controller ctl(s);
  std::vector<double> us;
  us.reserve(rec.states.size() * 4);
  size_t k = 0;
  double max_err = 0.0;
  for (auto _ : bs) {
    if (k == rec.states.size()) {
      k = 0;
      ctl.Reset();
    }
    const double t0 = NowUs();
    const auto& c = ctl.Step(rec.states[k], rec.times[k]);
    const double t1 = NowUs();
    benchmark::DoNotOptimize(c.tau.data());
    max_err = std::max(max_err, c.status.ee_error);
    us.push_back(t1 - t0);
    ++k;
  }
  std::sort(us.begin(), us.end());
  auto pct = [&us](double f) {
    return us.empty() ? 0.0 : us[std::min(us.size() - 1, static_cast<size_t>(f * static_cast<double>(us.size())))];
  };
  bs.counters["p50_us"] = pct(0.50);
  bs.counters["p99_us"] = pct(0.99);
  bs.counters["max_us"] = us.empty() ? 0.0 : us.back();
  bs.counters["max_ee_error_m"] = max_err;
}

const int kRegistered = [] {
  for (const char* file : {"paper.toml", "tool.toml"}) {
    for (const char* scheme : {"mtn", "iwt", "man", "mke", "mvn", "conventional_mtn", "pinv_man", "pinv_mvn"}) {
      const std::string name = std::string("ControllerStep/") + file + "/" + scheme;
      benchmark::RegisterBenchmark(name.c_str(), [scheme, file](benchmark::State& bs) {
        BM_ControllerStep(bs, scheme, file);
      })->Iterations(10501)->Unit(benchmark::kMicrosecond);
    }
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
