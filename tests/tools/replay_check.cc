// lvi_replay_check --log EVENTS.lcmlog --scenario FILE --scheme NAME [--key-file KEY]
//
// Issue 15's replay oracle: the torques a live lockstep run published are the ones a fresh
// control::Controller computes from the recorded states. Reads the logger's LCM event log
// (lcm::LogFile) through the checked readers (lvi/wire_view.h), feeds every state the run's
// commands answered, in seq order, into a fresh Controller built from the same scenario and
// scheme, with the task time of lockstep mode (controller/main/control_loop.cc: t = state.t -
// t of the first state answered, state.t = utime * 1e-6 as control::StateDecoder makes it), and
// compares each recorded command's torques bit for bit (memcmp of the doubles). A re-sent
// command (lockstep re-publication) is compared with the torque of the state it answers.
//
// Prints one JSON line {"ticks", "commands", "mismatches", "first_mismatch"}; exit 0 when every
// command matched and at least --min-ticks ticks were compared, 1 otherwise, 2 on bad input.
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "common/cli/run_main.h"
#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "lvi/channels.h"
#include "lvi/wire_view.h"

namespace {

struct RecordedState {
  int64_t utime_us = 0;
  std::vector<double> q, qd;
};
struct RecordedCommand {
  int64_t seq = 0, state_seq = 0;
  std::vector<double> tau;
};

struct Log {
  std::map<int64_t, RecordedState> states;  // by seq (a re-published state keeps its seq)
  std::vector<RecordedCommand> commands;    // in log order
};

Log ReadLog(const std::string& path, const lvi::wire::Authenticator& auth, int n) {
  lcm::LogFile file(path, "r");
  if (!file.good()) throw std::runtime_error("--log: cannot read \"" + path + "\"");
  lvi::wire::StateReader sr(n);
  lvi::wire::CommandReader cr(n);
  Log log;
  while (const lcm::LogEvent* ev = file.readNextEvent()) {
    if (ev->channel == lvi::kStateChannel &&
        sr.Read(auth, ev->channel, ev->data, ev->datalen) == lvi::wire::ViewCheck::kOk) {
      const lvi::wire::JointStateView& v = sr.view();
      log.states.emplace(v.seq, RecordedState{v.utime_us, std::vector<double>(v.q_rad, v.q_rad + n),
                                              std::vector<double>(v.qd_rad_s, v.qd_rad_s + n)});
    } else if (ev->channel == lvi::kCommandChannel &&
               cr.Read(auth, ev->channel, ev->data, ev->datalen) == lvi::wire::ViewCheck::kOk) {
      const lvi::wire::JointCommandView& v = cr.view();
      if ((v.flags & lvi::wire::kCommandFlagHello) != 0) continue;  // a hello, not a command
      log.commands.push_back({v.seq, v.state_seq, std::vector<double>(v.tau_nm, v.tau_nm + n)});
    }
  }
  return log;
}

int Run(const std::string& log_path, const std::string& scenario_path, const std::string& scheme,
        const std::string& key_file, int min_ticks) {
  lvi::control::Scenario sc = lvi::control::LoadScenarioFile(scenario_path);
  if (!scheme.empty()) sc.scheme = scheme;
  lvi::control::Controller ctl(sc);
  const int n = ctl.num_joints();
  const lvi::wire::Authenticator auth =
      key_file.empty() ? lvi::wire::Authenticator() : lvi::wire::Authenticator(lvi::wire::LoadKeyFile(key_file));
  const Log log = ReadLog(log_path, auth, n);
  if (log.commands.empty()) throw std::runtime_error("--log: no command in \"" + log_path + "\"");

  std::map<int64_t, std::vector<double>> replayed;  // state seq -> torque of the fresh controller
  lvi::control::JointState state;
  state.q.resize(n);
  state.qd.resize(n);
  double t0 = 0.0;
  int64_t last_seq = -1, mismatches = 0;
  std::string first;
  for (const RecordedCommand& c : log.commands) {
    auto it = replayed.find(c.state_seq);
    if (it == replayed.end()) {
      if (c.state_seq <= last_seq) throw std::runtime_error("command answers an older state " + std::to_string(c.state_seq));
      const auto s = log.states.find(c.state_seq);
      if (s == log.states.end()) throw std::runtime_error("state seq " + std::to_string(c.state_seq) + " is not in the log");
      for (int i = 0; i < n; ++i) {
        state.q[i] = s->second.q[static_cast<size_t>(i)];
        state.qd[i] = s->second.qd[static_cast<size_t>(i)];
      }
      state.t = static_cast<double>(s->second.utime_us) * 1e-6;
      state.seq = c.state_seq;
      if (last_seq < 0) t0 = state.t;
      const lvi::control::Command& cmd = ctl.Step(state, state.t - t0);
      it = replayed.emplace(c.state_seq, std::vector<double>(cmd.tau.data(), cmd.tau.data() + n)).first;
      last_seq = c.state_seq;
    }
    if (std::memcmp(it->second.data(), c.tau.data(), sizeof(double) * static_cast<size_t>(n)) != 0) {
      if (mismatches++ == 0) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "command seq %lld (state %lld): tau[0] recorded %.17g, replayed %.17g",
                      static_cast<long long>(c.seq), static_cast<long long>(c.state_seq), c.tau[0], it->second[0]);
        first = buf;
      }
    }
  }
  const auto ticks = static_cast<long long>(replayed.size());
  std::printf("{\"ticks\": %lld, \"commands\": %zu, \"mismatches\": %lld, \"first_mismatch\": \"%s\"}\n", ticks,
              log.commands.size(), static_cast<long long>(mismatches), first.c_str());
  return mismatches == 0 && ticks >= min_ticks ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"replays a lockstep run's event log into a fresh Controller; bit-identical torques", "lvi_replay_check"};
  std::string log, scenario, scheme, key_file;
  int min_ticks = 1000;
  app.add_option("--log", log, "the logger's events.lcmlog")->required();
  app.add_option("--scenario", scenario, "the scenario the run used")->required();
  app.add_option("--scheme", scheme, "the scheme the run used (default: the scenario's)");
  app.add_option("--key-file", key_file, "the run's key (default: verify nothing)");
  app.add_option("--min-ticks", min_ticks, "fewer ticks compared is a failure")->capture_default_str();
  return lvi::cli::RunMain(app, argc, argv, [&] { return Run(log, scenario, scheme, key_file, min_ticks); });
}
