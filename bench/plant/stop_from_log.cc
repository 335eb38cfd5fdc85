// The safe stop as recorded over LCM: reads an LCM event log (lvi_logger's events.lcmlog), takes
// the plant's states (joint_state_t on the state channel) and measures, from the states alone,
// the stop after the first MODE_RUNNING -> MODE_SAFE transition: the speed at the trip, the time
// until every |qd_i| stayed <= 1e-3 rad/s for 50 ms, the stopping distance per joint against
// qd^2 / (2 qdd_max), the drift over the following seconds while the plant stays in MODE_SAFE,
// and the largest applied |tau| / tau_max and finite-difference |qdd| / qdd_max.
//
// Usage: stop_from_log LOG [--urdf FILE] [--channel NAME]
// Bad input: one line on stderr, exit status 2.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/joint_state_t.hpp"

namespace {

struct State {
  double t;  // plant time, s
  int32_t mode;
  std::vector<double> q, qd, tau;
};

}  // namespace

int main(int argc, char** argv) {
  std::string log_path, urdf = LVI_DEFAULT_URDF, channel = lvi::kStateChannel;
  CLI::App app{"Measure the plant's safe stop from an LCM event log"};
  app.add_option("log", log_path, "LCM event log")->required();
  app.add_option("--urdf", urdf, "URDF of the plant's arm (limits)")->capture_default_str();
  app.add_option("--channel", channel, "state channel")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "stop_from_log: " << e.what() << "\n";
    return 2;
  }
  try {
    const lvi::model::Model m = lvi::model::LoadUrdfFile(urdf);
    lcm::LogFile log(log_path, "r");
    if (!log.good()) throw std::runtime_error("cannot open event log '" + log_path + "'");
    std::vector<State> states;
    int64_t last_seq = -1;
    for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
      if (ev->channel != channel) continue;
      lvi::joint_state_t s;
      if (s.decode(ev->data, 0, static_cast<int>(ev->datalen)) < 0) continue;
      if (s.num_joints != m.nq || s.seq <= last_seq) continue;  // re-publications, foreign states
      last_seq = s.seq;
      states.push_back({static_cast<double>(s.utime) * 1e-6, s.mode, s.q, s.qd, s.tau});
    }
    const int n = m.nq;
    size_t trip = 0;
    for (size_t k = 1; k < states.size(); ++k) {
      if (states[k - 1].mode == lvi::joint_state_t::MODE_RUNNING &&
          states[k].mode == lvi::joint_state_t::MODE_SAFE) {
        trip = k;
        break;
      }
    }
    if (trip == 0) throw std::runtime_error("no MODE_RUNNING -> MODE_SAFE transition in the log");
    // The state published after the first hold step: the hold started from states[trip - 1].
    const State& s0 = states[trip - 1];
    size_t end = trip;
    while (end < states.size() && states[end].mode == lvi::joint_state_t::MODE_SAFE) ++end;
    size_t ss = 0, in_band = 0;
    double max_tau = 0.0, max_qdd = 0.0;
    for (size_t k = trip; k < end; ++k) {
      bool band = true;
      for (int i = 0; i < n; ++i) {
        const auto u = static_cast<size_t>(i);
        band &= std::fabs(states[k].qd[u]) <= 1e-3;
        max_tau = std::max(max_tau, std::fabs(states[k].tau[u]) / m.tau_max[i]);
        const double dt = states[k].t - states[k - 1].t;
        if (dt > 0) max_qdd = std::max(max_qdd, std::fabs(states[k].qd[u] - states[k - 1].qd[u]) / dt / m.qdd_max[i]);
      }
      in_band = band ? in_band + 1 : 0;
      if (in_band >= 50 && ss == 0) ss = k;
    }
    std::printf("%zu states; trip at plant t = %.3f s; MODE_SAFE for %.3f s\n", states.size(), states[trip].t,
                states[end - 1].t - s0.t);
    if (ss == 0) {
      std::printf("no standstill (all |qd| <= 1e-3 rad/s for 50 states) while in MODE_SAFE\n");
      return 0;
    }
    std::printf("standstill (band held 50 ms) %.1f ms after the hold started; max |tau|/tau_max %.4f, "
                "max |dqd/dt|/qdd_max %.4f\n",
                (states[ss].t - s0.t) * 1e3, max_tau, max_qdd);
    std::printf("| joint | qd at trip (rad/s) | bound qd^2/(2 qdd_max) (rad) | stop distance (rad) | "
                "drift over the %.1f s after standstill (rad) |\n|---|---|---|---|---|\n",
                states[end - 1].t - states[ss].t);
    for (int i = 0; i < n; ++i) {
      const auto u = static_cast<size_t>(i);
      double drift = 0.0;
      for (size_t k = ss; k < end; ++k) drift = std::max(drift, std::fabs(states[k].q[u] - states[ss].q[u]));
      const double v = s0.qd[u];
      std::printf("| %d | %+.4f | %.3e | %.3e | %.1e |\n", i + 1, v, v * v / (2 * m.qdd_max[i]),
                  std::fabs(states[ss].q[u] - s0.q[u]), drift);
    }
  } catch (const std::exception& e) {
    std::cerr << "stop_from_log: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
