// lvi_controller: the fixed-rate (or lockstep) controller process. See docs/CONTROLLER.md.
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "common/cli/run_main.h"
#include "common/loop/cpu_latency.h"
#include "controller/control/controller.h"
#include "controller/control/resume.h"
#include "controller/control/scenario.h"
#include "common/transport/counters_json.h"
#include "controller/main/control_loop.h"
#include "lvi/channels.h"

namespace {
using namespace lvi::control;

volatile std::sig_atomic_t g_signalled = 0;
void OnSignal(int) {
  g_signalled = 1;
  RequestStop();
}

struct Cli {
  std::string scenario = "paper";  // scenarios/paper.toml of the data directory (common/paths)
  std::string scheme, mode = "realtime", key_file, task_clock = "plant", transport = "auto", reanchor = "periods",
              spacing = "release";
  double rate = 0.0;
  bool insecure = false, resume = false;
  // Real time: the PM QoS CPU-latency request held through the run (common/loop/cpu_latency.h).
  bool cpu_latency_request = true;
  int cpu_latency_us = 0;
  LoopOptions o;
};

void AddOptions(CLI::App& app, Cli& c) {
  LoopOptions& o = c.o;
  o.state_channel = lvi::kStateChannel;
  o.command_channel = lvi::kCommandChannel;
  o.status_channel = lvi::kStatusChannel;
  o.warm = true;  // the real-time default here (--no-warm); LoopOptions' own default is off
  app.add_option("--scenario", c.scenario, "scenario TOML file, or a name in the data directory's scenarios/ (paper, tool, ...)")->capture_default_str();
  app.add_option("--scheme", c.scheme, "override the scenario's scheme: " + SchemeNameList());
  app.add_option("--mode", c.mode, "realtime (fixed rate on the monotonic clock) or lockstep (driven by state messages)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))->capture_default_str();
  app.add_option("--rate", c.rate, "control rate in Hz, up to 10000 (default: the scenario's rate_hz)")
      ->check(CLI::Range(1.0, 10000.0));
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (default: LCM_DEFAULT_URL or LCM's default)");
  app.add_option("--key-file", c.key_file, "message-authentication key (32 bytes, mode 0600; lvi_keygen makes one); "
                                           "required unless --insecure")->envname("LVI_KEY_FILE");
  app.add_flag("--insecure", c.insecure, "run without a key: sign and verify nothing (a warning)");
  app.add_option("--state-channel", o.state_channel, "joint state channel")->capture_default_str();
  app.add_option("--target-channel", o.target_channel, "task_target_t channel ([targets] scenarios)")
      ->capture_default_str();
  app.add_option("--command-channel", o.command_channel, "command channel")->capture_default_str();
  app.add_option("--status-channel", o.status_channel, "control status channel")->capture_default_str();
  app.add_option("--fifo", o.fifo_priority, "run the control thread SCHED_FIFO at this priority (1-99)")
      ->check(CLI::Range(1, 99));
  app.add_flag("--mlockall", o.lock_memory, "lock all memory (mlockall)");
  app.add_option("--cpu", o.cpu, "pin the control thread to this CPU")->check(CLI::NonNegativeNumber);
  app.add_option("--cpu-latency-us", c.cpu_latency_us, "real time: hold the kernel's PM QoS CPU-latency request "
                                                       "(/dev/cpu_dma_latency, as cyclictest does) at this many us "
                                                       "for the whole run, so that idle CPUs do not enter deeper "
                                                       "idle states (they poll: power, heat); needs root, else a "
                                                       "one-line warning")
      ->check(CLI::Range(0, static_cast<int>(lvi::loop::kCpuLatencyMaxUs)))->capture_default_str();
  app.add_flag_callback("--no-cpu-latency-request", [&c] { c.cpu_latency_request = false; },
                        "real time: hold no CPU-latency request (idle CPUs may enter deep idle states between ticks)");
  app.add_flag("--quiet", o.quiet, "no progress lines on stderr");
  app.add_option("--transport", c.transport, "auto: in real time with a udpm:// URL, udpm (LCM's multicast wire format read "
                                             "by the loop's own thread), and in lockstep too when the URL says split=1; else lcm (lcm::LCM); "
                                             "lcm: always lcm (refuses split=1); udpm: always udpm")
      ->check(CLI::IsMember({"auto", "lcm", "udpm"}))->capture_default_str();
  app.add_flag("--resume", c.resume,
               "take over a task in progress (a restarted controller): wait for the first valid state, then finish "
               "the scenario's line from the measured configuration (q0 = measured q, line from fk(q) to the "
               "scenario's end point, duration scaled by the remaining length, at least 1 s); the summary gets a "
               "\"resume\" object");
  app.add_option("--state-timeout", o.state_timeout_s, "s without a new state before the plant is reported missing; "
                                                       "commanding stops")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--grace", o.grace_s, "s after the state timeout to wait for states to resume before exiting with status 3")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--startup-timeout", o.startup_timeout_s, "s to wait for the first state (exit 3 if none)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--phase-us", o.phase_us, "real time: a tick's release opens this long before its state is due, us")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--fresh-wait-us", o.fresh_wait_us, "real time: how long after its release a tick waits for a state "
                                                     "it has not answered yet, us (at most 80 % of the period)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--spin-us", o.spin_us, "real time, udpm transport: from each release poll for the state without "
                                         "sleeping for this long, us (at most the fresh-wait window; 0 = sleep). "
                                         "Saves a wake-up per state for the CPU time spun")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_flag("--warm,!--no-warm", o.warm, "real time (the default; --no-warm: off): at each release, before the state comes, rebuild the scheme's QP on the "
                                 "newest state and run the tick's wire code on copies (the MAC check and decode of "
                                 "the last state's datagram, the encode and signature of the last command; results "
                                 "unused: no command changes), so that the tick runs on warm caches; one QP build "
                                 "and one verify + sign of CPU per period (and a wake-up at the release without "
                                 "--spin-us)");
  app.add_flag_callback("--warm-qp-only", [&o] { o.warm_wire = false; },
                        "with --warm: rebuild the QP alone (no wire warm-up)");
  app.add_option("--reanchor", c.reanchor, "real time: a state more than half a period off the grid moves it by whole "
                                           "periods, keeping the phase the plant steps on (periods; a second one in a "
                                           "row: onto the arrival), or onto its arrival (arrival: the behaviour before)")
      ->check(CLI::IsMember({"periods", "arrival"}))->capture_default_str();
  app.add_option("--spacing", c.spacing, "real time: a tick starts at least half a period after the one before, or at "
                                         "its release if that comes first (release: a state that came after its "
                                         "release is answered at once), or never within half a period (half-period: "
                                         "the behaviour before)")
      ->check(CLI::IsMember({"release", "half-period"}))->capture_default_str();
  app.add_option("--task-clock", c.task_clock, "real time: task time from the plant's state time (plant) or from the "
                                               "controller's tick count (controller)")
      ->check(CLI::IsMember({"plant", "controller"}))->capture_default_str();
}

int64_t DrawSessionId() {
  std::random_device rd;
  std::uint64_t v = 0;
  while (v == 0) v = ((static_cast<std::uint64_t>(rd()) << 32) ^ rd()) & 0x7fffffffffffffffULL;  // positive
  return static_cast<int64_t>(v);
}

Scenario LoadScenario(const Cli& c) {
  Scenario sc = LoadScenarioFile(c.scenario);
  if (!c.scheme.empty()) {
    if (!IsKnownScheme(c.scheme)) {
      throw ScenarioError("--scheme: " + UnknownSchemeMessage(c.scheme));
    }
    sc.scheme = c.scheme;
  }
  if (c.rate > 0.0) sc.rate_hz = c.rate;
  return sc;
}

nlohmann::json ResumeJson(const ResumePlan& p, const JointState& st) {
  auto vec = [](const double* v, Eigen::Index n) { return std::vector<double>(v, v + n); };
  return {{"state_seq", st.seq}, {"q", vec(st.q.data(), st.q.size())}, {"start", vec(p.start.data(), 3)},
          {"end", vec(p.end.data(), 3)}, {"remaining_m", p.remaining_m},
          {"original_length_m", p.original_length_m}, {"duration", p.scenario.duration}};
}

// --resume: the first valid state (the loop's own checks), then the plan from it. Returns null
// (and fills `summary` for the report) when none came.
std::unique_ptr<Controller> Resume(Cli& c, const Controller& original, Scenario& sc, NodeTransport& tr,
                                   LoopSummary& summary, nlohmann::json& resume_json) {
  // The challenge is this controller's own session id: a state recorded before it started (a
  // replay of this run or another) never answers it, so the plan starts from the arm's real pose.
  StateReceiver rx(original.num_joints(), c.o.auth, c.o.state_channel, c.o.session_id);
  if (!WaitFirstState(tr, rx, c.o)) {
    summary.exit = g_signalled ? LoopExit::kInterrupted : LoopExit::kNoFirstState;
    summary.unauthenticated_bad_mac = rx.unauthenticated(lvi::wire::AuthCheck::kBadMac);
    summary.states_unauthenticated = rx.unauthenticated();
    summary.rejected_wrong_challenge = rx.counters().wrong_challenge;
    summary.states_rejected = rx.counters().rejected;
    summary.session_id = c.o.session_id;
    if (!g_signalled && !(rx.verified() == 0 && summary.unauthenticated_bad_mac > 0)) {
      std::fprintf(stderr, "lvi_controller: --resume: no valid state on %s within %.1f s\n",
                   c.o.state_channel.c_str(), c.o.startup_timeout_s);
    }
    return nullptr;
  }
  const ResumePlan plan = PlanResume(original.model(), sc, rx.state().q);
  resume_json = ResumeJson(plan, rx.state());
  sc = plan.scenario;
  if (!c.o.quiet) std::fprintf(stderr, "lvi_controller: --resume from state seq %lld: %s\n",
                               static_cast<long long>(rx.state().seq), resume_json.dump().c_str());
  return std::make_unique<Controller>(original.model(), sc);
}

int Exit(const LoopSummary& s, const LoopOptions& o) {
  if (s.exit == LoopExit::kNoFirstState && s.unauthenticated_bad_mac > 0 && s.states_accepted == 0) {
    // States arrived but none verified: not a missing plant but a key that differs.
    throw std::runtime_error(std::to_string(s.unauthenticated_bad_mac) + " state messages on " + o.state_channel +
                             " failed authentication (bad MAC) and none verified: this key is not the plant's "
                             "(wrong --key-file?)");
  }
  if (s.exit == LoopExit::kNoFirstState && s.rejected_wrong_challenge > 0 && s.states_accepted == 0) {
    std::fprintf(stderr, "lvi_controller: %lld verified states on %s answered another controller's challenge and "
                 "none this one's: another controller holds the plant (or the states are recordings)\n",
                 static_cast<long long>(s.rejected_wrong_challenge), o.state_channel.c_str());
  }
  switch (s.exit) {
    case LoopExit::kCompleted: return 0;
    case LoopExit::kInterrupted: return 1;
    case LoopExit::kPlantMissing:
    case LoopExit::kNoFirstState: return 3;
  }
  return 1;
}

// Opens the CPU-latency request into `held` and records it in s; refused: one line, none held.
void HoldCpuLatency(int us, std::optional<lvi::loop::CpuLatencyRequest>& held, LoopSummary& s) {
  held.emplace(us);
  if (held->held()) {
    s.cpu_latency_request_us = held->us();
  } else {
    std::fprintf(stderr, "%s\n", held->RefusedWarning("lvi_controller").c_str());
  }
}

int Run(Cli& c) {
  LoopOptions& o = c.o;
  o.auth = lvi::wire::Authenticator::FromOptions(c.key_file, c.insecure);
  Scenario sc = LoadScenario(c);
  o.rate_hz = sc.rate_hz;
  o.mode = c.mode == "lockstep" ? LoopMode::kLockstep : LoopMode::kRealtime;
  o.session_id = DrawSessionId();
  o.task_clock_plant = c.task_clock == "plant";
  o.reanchor = c.reanchor == "periods" ? Reanchor::kPeriods : Reanchor::kArrival;
  o.spacing = c.spacing == "release" ? Spacing::kRelease : Spacing::kHalfPeriod;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  // SCHED_FIFO, pinning and mlockall first: LCM's receive thread (started by the subscription
  // below) inherits them, so nothing between the socket and the tick runs at normal priority.
  LoopSummary rt;
  ApplyRealtimeOptions(o, rt);
  o.apply_realtime = false;
  std::optional<lvi::loop::CpuLatencyRequest> cpu_latency;  // held until Run returns
  if (o.mode == LoopMode::kRealtime && c.cpu_latency_request) HoldCpuLatency(c.cpu_latency_us, cpu_latency, rt);
  // The one transport: --resume's wait, then the loop.
  std::unique_ptr<lcm::LCM> lcm;
  std::unique_ptr<NodeTransport> transport;
  // auto: udpm only in real time. In lockstep the loop's speed is the whole pipeline's, and with
  // udpm it outruns lvi_logger's recording on a loaded machine (dropped messages); lockstep
  // latency is not a goal.
  // split=1 (one port per direction) is read by udpm only, in either mode.
  const bool split = lvi::transport::IsSplitUrl(o.lcm_url);
  if (split && c.transport == "lcm") throw std::runtime_error(lvi::transport::SplitNeedsUdpm(o.lcm_url));
  const bool udpm = c.transport == "udpm" ||
                    (c.transport == "auto" && (o.mode == LoopMode::kRealtime || split) &&
                     UdpmTransport::Handles(o.lcm_url));
  if (udpm) {
    transport = std::make_unique<UdpmTransport>(o.lcm_url, o.state_channel, o.target_channel, nullptr,
                                                o.command_channel);
  } else {
    lcm = std::make_unique<lcm::LCM>(o.lcm_url);
    if (!lcm->good()) throw std::runtime_error("cannot open LCM with URL '" + o.lcm_url + "'");
    transport = std::make_unique<LcmTransport>(*lcm, o.state_channel, o.target_channel);
  }
  LoopSummary summary;
  summary.mode = c.mode;
  summary.scheme = sc.scheme;
  summary.rate_hz = o.rate_hz;
  nlohmann::json resume_json;  // null unless --resume planned
  // Built before the wait: the scenario is checked in full (q0, frame, scheme, limits) first.
  std::unique_ptr<Controller> controller = std::make_unique<Controller>(sc);
  // Warned only once every input is valid, so that a bad file still gives one line.
  if (!o.auth.secure()) std::fprintf(stderr, "%s\n", lvi::wire::InsecureWarning("lvi_controller").c_str());
  if (c.resume) controller = Resume(c, *controller, sc, *transport, summary, resume_json);
  if (controller && g_signalled) {
    summary.exit = LoopExit::kInterrupted;  // a signal during the --resume wait: no loop
  } else if (controller) {
    if (!o.quiet) std::fprintf(stderr, "lvi_controller: scenario %s, scheme %s, %s at %.0f Hz, session %lld\n",
                               sc.name.c_str(), sc.scheme.c_str(), c.mode.c_str(), o.rate_hz,
                               static_cast<long long>(o.session_id));
    summary = RunControlLoop(*controller, *transport, o);
  }
  summary.fifo_active = rt.fifo_active;
  summary.memory_locked = rt.memory_locked;
  summary.cpu_pinned = rt.cpu_pinned;
  summary.cpu_latency_request_us = rt.cpu_latency_request_us;
  const int code = Exit(summary, o);
  nlohmann::json j = nlohmann::json::parse(SummaryJson(summary));
  if (c.resume) j["resume"] = resume_json;
  if (const auto* u = dynamic_cast<const UdpmTransport*>(transport.get())) {
    j["transport"] = lvi::transport::CountersJson(u->counters());
  }
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lvi_controller: QP redundancy resolution + LVI solver + torque law, over LCM", "lvi_controller"};
  Cli c;
  AddOptions(app, c);
  return lvi::cli::RunMain(app, argc, argv, [&c] { return Run(c); });
}
