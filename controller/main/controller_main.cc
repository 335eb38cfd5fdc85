// lvi_controller: the fixed-rate (or lockstep) controller process. See docs/CONTROLLER.md.
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <random>
#include <string>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "controller/control/controller.h"
#include "controller/control/resume.h"
#include "controller/control/scenario.h"
#include "controller/lcm/controller_lcm.h"
#include "controller/main/control_loop.h"
#include "lvi/channels.h"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"

namespace {

volatile std::sig_atomic_t g_signalled = 0;
void OnSignal(int) {
  g_signalled = 1;
  lvi::control::RequestStop();
}

// --resume: the first state that passes the same checks as the loop's (the MAC, the layout
// before lcm-gen's decode, then StateDecoder: size, finite values, plant run, seq). Never throws
// out of the LCM callback.
class FirstStateWaiter {
 public:
  FirstStateWaiter(int n, const lvi::wire::Authenticator& auth) : decoder_(n), auth_(auth) {
    state_.q.setZero(n);
    state_.qd.setZero(n);
  }
  void HandleRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    try {
      if (have_) return;
      const int len = static_cast<int>(rbuf->data_size);
      const lvi::wire::AuthCheck a = auth_.Verify(channel, rbuf->data, len);
      auth_counters_.Count(a);
      if (a != lvi::wire::AuthCheck::kOk) return;
      if (!lvi::JointStateLayoutOk(rbuf->data, len) || msg_.decode(rbuf->data, 0, len) != len) return;
      have_ = decoder_.Decode(msg_, state_, meta_) == lvi::control::StateCheck::kAccepted;
    } catch (...) {
      // counted as nothing: the next state is tried
    }
  }
  bool have() const { return have_; }
  const lvi::control::JointState& state() const { return state_; }
  const lvi::wire::AuthCounters& auth() const { return auth_counters_; }

 private:
  lvi::control::StateDecoder decoder_;
  const lvi::wire::Authenticator& auth_;
  lvi::wire::AuthCounters auth_counters_;
  lvi::joint_state_t msg_{};
  lvi::control::JointState state_;
  lvi::control::StateMeta meta_;
  bool have_ = false;
};

// Waits up to timeout_s for the first valid state; false on timeout or a signal.
bool WaitFirstState(const lvi::control::LoopOptions& o, FirstStateWaiter& w) {
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL '" + o.lcm_url + "'");
  lcm.subscribe(o.state_channel, &FirstStateWaiter::HandleRaw, &w);
  const int rounds = static_cast<int>(o.startup_timeout_s * 1000.0 / 20.0) + 1;
  for (int i = 0; i < rounds && !w.have() && g_signalled == 0; ++i) lcm.handleTimeout(20);
  return w.have();
}

std::string Vec(const double* v, int n) {
  std::string s = "[";
  char buf[40];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof(buf), i ? ",%.17g" : "%.17g", v[i]);
    s += buf;
  }
  return s + "]";
}

// The resume facts as a JSON object (no JSON library in this binary).
std::string ResumeJson(const lvi::control::ResumePlan& p, const lvi::control::JointState& st) {
  char buf[160];
  std::string s = "{\"state_seq\":" + std::to_string(st.seq) +
                  ",\"q\":" + Vec(st.q.data(), static_cast<int>(st.q.size())) +
                  ",\"start\":" + Vec(p.start.data(), 3) + ",\"end\":" + Vec(p.end.data(), 3);
  std::snprintf(buf, sizeof(buf), ",\"remaining_m\":%.17g,\"original_length_m\":%.17g,\"duration\":%.17g}",
                p.remaining_m, p.original_length_m, p.scenario.duration);
  return s + buf;
}

int64_t DrawSessionId() {
  std::random_device rd;
  std::uint64_t v = 0;
  while (v == 0 || static_cast<int64_t>(v) <= 0) {
    v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    v &= 0x7fffffffffffffffULL;  // positive: easier to read in logs
  }
  return static_cast<int64_t>(v);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace lvi::control;
  CLI::App app{"lvi_controller: QP redundancy resolution + LVI solver + torque law, over LCM"};
  std::string scenario_path = "paper";  // scenarios/paper.toml of the data directory (common/paths)
  std::string scheme;
  std::string mode = "realtime";
  double rate = 0.0;
  LoopOptions o;
  o.state_channel = lvi::kStateChannel;
  o.command_channel = lvi::kCommandChannel;
  o.status_channel = lvi::kStatusChannel;
  app.add_option("--scenario", scenario_path, "scenario TOML file, or a name in the data directory's scenarios/ (paper, tool, ...)")->capture_default_str();
  app.add_option("--scheme", scheme, "override the scenario's scheme: " + SchemeNameList());
  app.add_option("--mode", mode, "realtime (fixed rate on the monotonic clock) or lockstep "
                                 "(driven by state messages)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->capture_default_str();
  app.add_option("--rate", rate, "control rate in Hz, up to 10000 (default: the scenario's rate_hz)")
      ->check(CLI::Range(1.0, 10000.0));
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (default: LCM_DEFAULT_URL or LCM's default)");
  std::string key_file;
  bool insecure = false;
  app.add_option("--key-file", key_file,
                 "message-authentication key (32 bytes, mode 0600; lvi_keygen makes one); "
                 "required unless --insecure")
      ->envname("LVI_KEY_FILE");
  app.add_flag("--insecure", insecure, "run without a key: sign and verify nothing (a warning)");
  app.add_option("--state-channel", o.state_channel, "joint state channel")->capture_default_str();
  app.add_option("--command-channel", o.command_channel, "command channel")->capture_default_str();
  app.add_option("--status-channel", o.status_channel, "control status channel")->capture_default_str();
  app.add_option("--fifo", o.fifo_priority, "run the control thread SCHED_FIFO at this priority (1-99)")
      ->check(CLI::Range(1, 99));
  app.add_flag("--mlockall", o.lock_memory, "lock all memory (mlockall)");
  app.add_option("--cpu", o.cpu, "pin the control thread to this CPU")->check(CLI::NonNegativeNumber);
  app.add_flag("--quiet", o.quiet, "no progress lines on stderr");
  bool resume = false;
  app.add_flag("--resume", resume,
               "take over a task in progress (a restarted controller): wait for the first valid "
               "state, then finish the scenario's line from the measured configuration (q0 = "
               "measured q, line from fk(q) to the scenario's end point, duration scaled by the "
               "remaining length, at least 1 s); the summary gets a \"resume\" object");
  app.add_option("--state-timeout", o.state_timeout_s,
                 "s without a new state before the plant is reported missing; commanding stops")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--grace", o.grace_s,
                 "s after the state timeout to wait for states to resume before exiting with status 3")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--startup-timeout", o.startup_timeout_s, "s to wait for the first state (exit 3 if none)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--phase-us", o.phase_us, "real time: tick offset after the first state's arrival, us")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--fresh-wait-us", o.fresh_wait_us,
                 "real time: how long a tick waits for a state it has not answered yet, us")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();

  std::string task_clock = "plant";
  app.add_option("--task-clock", task_clock,
                 "real time: task time from the plant's state time (plant) or from the controller's "
                 "tick count (controller)")
      ->check(CLI::IsMember({"plant", "controller"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "lvi_controller: %s\n", e.what());
    return 2;
  }

  LoopSummary summary;
  std::string resume_json;
  try {
    o.auth = lvi::wire::Authenticator::FromOptions(key_file, insecure);
    Scenario sc = LoadScenarioFile(scenario_path);
    if (!scheme.empty()) {
      if (!IsKnownScheme(scheme)) {
        throw ScenarioError("--scheme: " + UnknownSchemeMessage(scheme));
      }
      sc.scheme = scheme;
    }
    if (rate > 0.0) sc.rate_hz = rate;
    o.rate_hz = sc.rate_hz;
    o.mode = mode == "lockstep" ? LoopMode::kLockstep : LoopMode::kRealtime;
    o.session_id = DrawSessionId();
    o.task_clock_plant = task_clock == "plant";
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::unique_ptr<Controller> controller;
    // Warned only once every input is valid, so that a bad file still gives one line.
    const auto warn_insecure = [&o] {
      if (!o.auth.secure()) std::fprintf(stderr, "%s\n", lvi::wire::InsecureWarning("lvi_controller").c_str());
    };
    if (resume) {
      // The scenario is checked in full (q0, frame, scheme, limits) before the wait.
      const Controller original(sc);
      FirstStateWaiter waiter(original.num_joints(), o.auth);
      warn_insecure();
      if (!WaitFirstState(o, waiter)) {
        summary.mode = mode;
        summary.scheme = sc.scheme;
        summary.rate_hz = o.rate_hz;
        summary.exit = g_signalled ? LoopExit::kInterrupted : LoopExit::kNoFirstState;
        summary.unauthenticated_bad_mac = waiter.auth().bad_mac;
        summary.states_unauthenticated = waiter.auth().dropped();
        if (!g_signalled && waiter.auth().ok == 0 && waiter.auth().bad_mac > 0) {
          // Reported below as a wrong key.
        } else if (!g_signalled) {
          std::fprintf(stderr, "lvi_controller: --resume: no valid state on %s within %.1f s\n",
                       o.state_channel.c_str(), o.startup_timeout_s);
        }
      } else {
        const ResumePlan plan = PlanResume(original.model(), sc, waiter.state().q);
        resume_json = ResumeJson(plan, waiter.state());
        sc = plan.scenario;
        if (!o.quiet) {
          std::fprintf(stderr,
                       "lvi_controller: --resume from state seq %lld: line (%.6f, %.6f, %.6f) -> (%.6f, "
                       "%.6f, %.6f) m, %.6f of %.6f m left, duration %.3f s\n",
                       static_cast<long long>(waiter.state().seq), plan.start.x(), plan.start.y(),
                       plan.start.z(), plan.end.x(), plan.end.y(), plan.end.z(), plan.remaining_m,
                       plan.original_length_m, sc.duration);
        }
        controller = std::make_unique<Controller>(original.model(), sc);
      }
    } else {
      controller = std::make_unique<Controller>(sc);
      warn_insecure();
    }
    if (controller && g_signalled) {
      // A signal during the --resume wait/plan: report it without starting the loop.
      summary.mode = mode;
      summary.scheme = sc.scheme;
      summary.rate_hz = o.rate_hz;
      summary.exit = LoopExit::kInterrupted;
    } else if (controller) {
      if (!o.quiet) {
        std::fprintf(stderr, "lvi_controller: scenario %s, scheme %s, %s at %.0f Hz, session %lld\n",
                     sc.name.c_str(), sc.scheme.c_str(), mode.c_str(), o.rate_hz,
                     static_cast<long long>(o.session_id));
      }
      summary = RunControlLoop(*controller, o);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lvi_controller: %s\n", e.what());
    return 2;
  }
  if (summary.exit == LoopExit::kNoFirstState && summary.unauthenticated_bad_mac > 0 &&
      summary.states_accepted == 0) {
    // States arrived but none verified: not a missing plant but a key that differs.
    std::fprintf(stderr,
                 "lvi_controller: %lld state messages on %s failed authentication (bad MAC) and none "
                 "verified: this key is not the plant's (wrong --key-file?)\n",
                 static_cast<long long>(summary.unauthenticated_bad_mac), o.state_channel.c_str());
    return 2;
  }
  std::string js = SummaryJson(summary);
  if (resume && !js.empty() && js.back() == '}') {
    js.pop_back();
    js += ",\"resume\":" + (resume_json.empty() ? std::string("null") : resume_json) + "}";
  }
  std::printf("%s\n", js.c_str());
  std::fflush(stdout);
  switch (summary.exit) {
    case LoopExit::kCompleted: return 0;
    case LoopExit::kInterrupted: return 1;
    case LoopExit::kPlantMissing:
    case LoopExit::kNoFirstState: return 3;
  }
  return 1;
}
