#pragma once
// The closed loop in one process: the controller core and the Bullet plant core, run in
// lockstep as fast as the machine allows, for sweeps and tests (lvi_sim, tests/integration).
//
// Two transports, same loop semantics (the plant's lockstep: state k -> command answering k ->
// one plant step of 1/rate s -> state k+1):
//
//   kDirect  direct calls, no LCM: the runner builds the joint_state_t the plant adapter
//            publishes (plant::FillState), hands it to the controller's ControllerNode
//            (controller/lcm/controller_node.h: StateDecoder, Controller::Step, ToLcm), offers the
//            command to the plant's CommandFilter and steps BulletPlant with the torque in
//            force. The fastest path; bit-for-bit the messages of a lockstep run.
//   kMemq    the real adapters over one lcm::LCM("memq://"): the plant's own lockstep loop
//            (plant::RunPlantLoop with its PlantLcmAdapter) publishes states; the same
//            ControllerNode, subscribed on the same LCM (bytes -> MAC -> layout -> decode ->
//            checks -> Controller::Step -> command then status published), answers them inside
//            the loop's handle(); a Logger (the lvi_logger core) subscribed to every channel
//            feeds RunMetrics and writes the event log and CSV.
//
// Either way RunMetrics (the logger's core) computes the summary, with mode = "sim".
//
// Models: the controller uses the scenario's model (URDF + the scenario's limit overrides).
// The plant and the metrics use the URDF's own limits (the physical arm), as lvi_logger does.
//
// Time: plant time is the step count / rate; the controller's task time is the plant time of
// the state it answers. The run stops after llround(stop_time * rate) plant steps, where
// stop_time is SimSettings::stop_time or, if 0, the scenario's duration + hold; the state after
// the last step is published too (so the metrics see the final state).
//
// Wall clock: the runner (the loop) is allowed to read it. With measure_timing = true,
// control_status_t.tick_us / solve_us and publish_wall_utime are measurements; with false they
// are 0 in kDirect (every message, and the event log whose timestamps are then plant time in
// us, is a pure function of the inputs). In kMemq the plant loop and LCM always stamp wall
// time (publish_wall_utime of states, event-log timestamps); solve_us stays the solver's own.
//
// Determinism: the session id is fixed (SimSettings::session_id, default 1), so two runs of the
// same scenario give the same messages apart from the wall-clock fields above.
//
// Errors: a bad scenario, scheme or setting throws std::invalid_argument / ScenarioError /
// ModelError / PlantError with a one-line message before the loop starts; an output file that
// cannot be opened throws std::runtime_error. Inside the loop nothing throws out of an LCM
// callback (the controller node catches, counts and keeps going).

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "controller/control/scenario.h"
#include "sim/targets_file.h"
#include "plant/bullet_plant.h"
#include "metrics/model_limits.h"
#include "metrics/run_metrics.h"

namespace lvi::tools {

enum class SimTransport { kDirect, kMemq };
const char* ToString(SimTransport t);                 // "direct", "memq"
// Parses "direct" / "memq"; throws std::invalid_argument otherwise.
SimTransport ParseSimTransport(const std::string& name);
// True for both (lvi_sim_core always links the plant's adapter and loops; kept for callers).
bool SimTransportAvailable(SimTransport t);

// Called about once per simulated second (and never from inside an LCM callback's error path).
struct SimProgress {
  double sim_time_s = 0.0;
  int64_t ticks = 0;
  double ee_error_max_m = 0.0;
  double wall_s = 0.0;
  bool diverged = false;
};

// Every default in one place.
struct SimSettings {
  std::string scheme;            // "" = the scenario's; else one of control::kSchemeNames
  double rate_hz = 0.0;          // 0 = the scenario's; else in [1, 10000] Hz
  double stop_time = 0.0;        // s of plant time, 0 = scenario duration + hold
  SimTransport transport = SimTransport::kDirect;
  int64_t session_id = 1;        // the controller's session id (non-zero; fixed for determinism)
  bool measure_timing = true;    // see the header comment
  std::string event_log_path;    // "" = none; an LCM event log (lcm-logplayer) of every message
  std::string csv_path;          // "" = none; RunMetrics' per-tick rows
  plant::PlantSettings plant;    // dt is overridden by 1 / rate
  MetricsSettings metrics;       // rate_hz is overridden by the run's rate
  // s, kMemq: the plant loop's lockstep re-publication timeout. memq cannot lose a message, so a
  // re-publication would only mean this process was descheduled for that long (a loaded machine);
  // the default keeps runs free of them. Tests set it small to exercise the path.
  double republish_timeout = 5.0;
  // s of wall time after which a kMemq run is stopped (then not completed); 0 = no limit.
  double wall_timeout = 0.0;
  std::function<void(const SimProgress&)> progress;  // empty = no progress
  // [targets] scenarios, kDirect only: each submitted to the controller (Controller::SubmitTarget,
  // the scenario's frame) before the first tick whose task time is >= its t.
  std::vector<TimedTarget> targets;
  // kDirect only: called with every per-tick row, the rows the CSV gets (in addition to it, if
  // csv_path is set), from the loop's thread; empty = none (lvictl.simulate's in-memory ticks).
  RunMetrics::RowSink row_sink;
};

struct SimResult {
  nlohmann::json summary;        // RunMetrics::Summary(mode = "sim") plus a "sim" object
  bool completed = false;        // every planned tick ran and the run did not diverge
  int64_t ticks = 0;             // commands produced
  int64_t plant_steps = 0;
  int64_t planned_steps = 0;
  double wall_s = 0.0;           // wall time of the loop
  int64_t controller_rejected_states = 0;
  int64_t plant_rejected_commands = 0;
  int64_t fallbacks = 0;
  int64_t handler_errors = 0;    // exceptions caught in LCM callbacks (kMemq)
};

// Runs one scenario. Throws before the loop on bad input (see above).
SimResult RunSim(const control::Scenario& scenario, const SimSettings& settings);

// Loads `path` and runs it (ScenarioError for a bad file).
SimResult RunSimFile(const std::string& scenario_path, const SimSettings& settings);

// One human-readable line: scheme, completed, ticks, EE error max/rms, violations, torque, solver.
std::string SummaryLine(const nlohmann::json& summary);

}  // namespace lvi::tools
