// lvi_controller: the fixed-rate (or lockstep) controller process. See docs/CONTROLLER.md.
#include <csignal>
#include <cstdio>
#include <exception>
#include <random>
#include <string>

#include <CLI/CLI.hpp>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/main/control_loop.h"
#include "lvi/channels.h"

namespace {

void OnSignal(int) { lvi::control::RequestStop(); }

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
  std::string scenario_path = std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml";
  std::string scheme;
  std::string mode = "realtime";
  double rate = 0.0;
  LoopOptions o;
  o.state_channel = lvi::kStateChannel;
  o.command_channel = lvi::kCommandChannel;
  o.status_channel = lvi::kStatusChannel;
  app.add_option("--scenario", scenario_path, "scenario TOML file")->capture_default_str();
  app.add_option("--scheme", scheme, "override the scenario's scheme: mtn, iwt, man, mke, mvn, "
                                     "conventional_mtn, pinv_man, pinv_mvn");
  app.add_option("--mode", mode, "realtime (fixed rate on the monotonic clock) or lockstep "
                                 "(driven by state messages)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->capture_default_str();
  app.add_option("--rate", rate, "control rate in Hz, up to 10000 (default: the scenario's rate_hz)")
      ->check(CLI::Range(1.0, 10000.0));
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (default: LCM_DEFAULT_URL or LCM's default)");
  app.add_option("--state-channel", o.state_channel, "joint state channel")->capture_default_str();
  app.add_option("--command-channel", o.command_channel, "command channel")->capture_default_str();
  app.add_option("--status-channel", o.status_channel, "control status channel")->capture_default_str();
  app.add_option("--fifo", o.fifo_priority, "run the control thread SCHED_FIFO at this priority (1-99)")
      ->check(CLI::Range(1, 99));
  app.add_flag("--mlockall", o.lock_memory, "lock all memory (mlockall)");
  app.add_option("--cpu", o.cpu, "pin the control thread to this CPU")->check(CLI::NonNegativeNumber);
  app.add_flag("--quiet", o.quiet, "no progress lines on stderr");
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
  try {
    Scenario sc = LoadScenarioFile(scenario_path);
    if (!scheme.empty()) {
      if (!IsKnownScheme(scheme)) {
        throw ScenarioError("--scheme: unknown scheme \"" + scheme +
                            "\" (expected mtn, iwt, man, mke, mvn, conventional_mtn, pinv_man, pinv_mvn)");
      }
      sc.scheme = scheme;
    }
    if (rate > 0.0) sc.rate_hz = rate;
    o.rate_hz = sc.rate_hz;
    o.mode = mode == "lockstep" ? LoopMode::kLockstep : LoopMode::kRealtime;
    o.session_id = DrawSessionId();
    o.task_clock_plant = task_clock == "plant";
    Controller controller(sc);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    if (!o.quiet) {
      std::fprintf(stderr, "lvi_controller: scenario %s, scheme %s, %s at %.0f Hz, session %lld\n",
                   sc.name.c_str(), sc.scheme.c_str(), mode.c_str(), o.rate_hz,
                   static_cast<long long>(o.session_id));
    }
    summary = RunControlLoop(controller, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lvi_controller: %s\n", e.what());
    return 2;
  }
  std::printf("%s\n", SummaryJson(summary).c_str());
  std::fflush(stdout);
  switch (summary.exit) {
    case LoopExit::kCompleted: return 0;
    case LoopExit::kInterrupted: return 1;
    case LoopExit::kPlantMissing:
    case LoopExit::kNoFirstState: return 3;
  }
  return 1;
}
