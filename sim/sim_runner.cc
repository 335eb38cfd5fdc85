#include "sim/sim_runner.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "common/clock/clock.h"

#include "controller/control/controller.h"
#include "controller/lcm/controller_lcm.h"
#include "controller/lcm/controller_node.h"
#include "controller/lcm/target_summary.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_view.h"
#include "plant/command_filter.h"
#include "metrics/logger.h"
#include "plant/plant_lcm.h"
#include "plant/plant_loop.h"

namespace lvi::tools {

namespace {

using SteadyClock = std::chrono::steady_clock;

using control::Publisher;
using lvi::clock::WallUs;
int64_t SteadyNs() { return lvi::clock::MonotonicNs(); }

double Seconds(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The run's parameters after the overrides, checked.
struct Plan {
  control::Scenario scenario;
  double rate_hz = 0.0;
  int64_t steps = 0;  // plant steps
};

Plan MakePlan(const control::Scenario& in, const SimSettings& s) {
  Plan p;
  p.scenario = in;
  // Without timing the solver reads no clock for Info::solve_us either (the node zeroes it).
  if (!s.measure_timing) p.scenario.solver.measure_solve_time = false;
  if (!s.scheme.empty()) {
    if (!control::IsKnownScheme(s.scheme)) {
      throw std::invalid_argument(control::UnknownSchemeMessage(s.scheme));
    }
    p.scenario.scheme = s.scheme;
  }
  if (s.rate_hz != 0.0) {
    if (!std::isfinite(s.rate_hz) || s.rate_hz < 1.0 || s.rate_hz > 10000.0) {
      std::ostringstream m;
      m << "rate must be in [1, 10000] Hz, got " << s.rate_hz;
      throw std::invalid_argument(m.str());
    }
    p.scenario.rate_hz = s.rate_hz;
  }
  p.rate_hz = p.scenario.rate_hz;
  if (!std::isfinite(s.stop_time) || s.stop_time < 0.0) {
    std::ostringstream m;
    m << "stop time must be >= 0 s (0 = the scenario's duration + hold), got " << s.stop_time;
    throw std::invalid_argument(m.str());
  }
  const double stop = s.stop_time > 0.0 ? s.stop_time : p.scenario.total_time();
  p.steps = static_cast<int64_t>(std::llround(stop * p.rate_hz));
  if (p.steps < 1) {
    std::ostringstream m;
    m << "stop time " << stop << " s is shorter than one tick at " << p.rate_hz << " Hz";
    throw std::invalid_argument(m.str());
  }
  if (s.session_id == 0) throw std::invalid_argument("session id must be non-zero, got 0");
  return p;
}

Eigen::VectorXd Q0Of(const control::Scenario& s, int n) {
  if (static_cast<int>(s.q0.size()) != n) {
    throw std::invalid_argument("scenario q0: expected " + std::to_string(n) + " joints, got " +
                                std::to_string(s.q0.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
}

// The controller's node (controller/lcm/controller_node.h, the one lvi_controller's loops use),
// set up for a lockstep run in one process: no key (zero MAC), wall-clock fields only with
// measure_timing.
control::NodeOptions SimNodeOptions(const SimSettings& s) {
  control::NodeOptions n;
  n.session_id = s.session_id;  // channels: the lvi/channels.h defaults
  n.measure_timing = s.measure_timing;
  return n;
}

// One lockstep answer of the node: true when node.command_msg()/status_msg() hold messages to
// publish for this state (a new command, or the last one again for a re-published state).
bool Answer(control::ControllerNode& node, control::StateEvent e, Publisher* out) {
  if (e == control::StateEvent::kRepublished) return node.Resend(out);
  if (e != control::StateEvent::kNew) return false;
  // Task time = plant time of the state answered (lockstep).
  const int64_t t_in = SteadyNs();
  node.Tick(node.receiver().state().t, t_in, 0, out);
  return true;
}

// Writes messages to an LCM event log (kDirect).
class EventWriter {
 public:
  explicit EventWriter(const std::string& path) {
    if (path.empty()) return;
    file_ = std::make_unique<lcm::LogFile>(path, "w");
    if (!file_->good()) throw std::runtime_error("cannot open event log '" + path + "' for writing");
  }
  template <typename Msg>
  void Write(const std::string& channel, const Msg& msg, int64_t timestamp) {
    if (!file_) return;
    const int size = msg.getEncodedSize();
    if (static_cast<int>(buf_.size()) < size) buf_.resize(static_cast<size_t>(size));
    msg.encode(buf_.data(), 0, size);
    lcm::LogEvent ev{};
    ev.eventnum = eventnum_++;
    ev.timestamp = timestamp;
    ev.channel = channel;
    ev.datalen = size;
    ev.data = buf_.data();
    if (file_->writeEvent(&ev) != 0) ++errors_;
  }
  int64_t errors() const { return errors_; }

 private:
  std::unique_ptr<lcm::LogFile> file_;
  std::vector<uint8_t> buf_;
  int64_t eventnum_ = 0;
  int64_t errors_ = 0;
};

// The plant run id of in-process runs (lvi_plant draws a random one; here the run is one
// process and deterministic).
constexpr int64_t kSimPlantSession = 1;

plant::FilterSettings SimFilterSettings() {
  plant::FilterSettings fs;
  fs.plant_session_id = kSimPlantSession;
  return fs;
}

int32_t FlagsOf(const plant::StepInfo& info) {
  int32_t flags = 0;
  if (info.torque_saturated) flags |= lvi::joint_state_t::FLAG_TORQUE_SATURATED;
  if (info.at_position_limit) flags |= lvi::joint_state_t::FLAG_AT_POSITION_LIMIT;
  return flags;
}

class CsvSink {
 public:
  CsvSink(const std::string& path, const RunMetrics& metrics) {
    if (path.empty()) return;
    os_.open(path, std::ios::out | std::ios::trunc);
    if (!os_) throw std::runtime_error("cannot open CSV '" + path + "' for writing");
    WriteCsvHeader(os_, metrics.num_joints(), metrics.prismatic());
  }
  bool enabled() const { return os_.is_open(); }
  void Row(const TickRow& r) { WriteCsvRow(os_, r); }
  void Close() {
    if (!os_.is_open()) return;
    os_.flush();
    if (!os_) throw std::runtime_error("error writing the CSV");
    os_.close();
  }

 private:
  std::ofstream os_;
};

struct Progress {
  const SimSettings& settings;
  const RunMetrics& metrics;
  SteadyClock::time_point start;
  double next_t = 1.0;
  void Maybe(double t, int64_t ticks) {
    if (!settings.progress || t + 1e-9 < next_t) return;
    while (next_t <= t + 1e-9) next_t += 1.0;
    SimProgress p;
    p.sim_time_s = t;
    p.ticks = ticks;
    p.ee_error_max_m = metrics.ee_error_max_m();
    p.wall_s = Seconds(start, SteadyClock::now());
    p.diverged = metrics.diverged();
    settings.progress(p);
  }
};

void RunDirect(const Plan& plan, const SimSettings& s, control::Controller& ctl,
               plant::BulletPlant& plant, RunMetrics& metrics, SimResult& r) {
  plant::CommandFilter filter(plant.nq(), SimFilterSettings());
  control::ControllerNode node(ctl, SimNodeOptions(s));
  EventWriter log(s.event_log_path);
  CsvSink csv(s.csv_path, metrics);
  if (csv.enabled() || s.row_sink) {
    metrics.SetRowSink([&csv, &s](const TickRow& row) {
      if (csv.enabled()) csv.Row(row);
      if (s.row_sink) s.row_sink(row);
    });
  }

  lvi::joint_state_t state{};
  const std::string state_ch = lvi::kStateChannel, cmd_ch = lvi::kCommandChannel,
                    status_ch = lvi::kStatusChannel;
  auto stamp = [&](int64_t plant_utime) { return s.measure_timing ? WallUs() : plant_utime; };
  Progress progress{s, metrics, SteadyClock::now()};
  const auto t0 = SteadyClock::now();
  int32_t flags = 0;
  size_t next_target = 0;
  // As over LCM (the memq path): the plant publishes state 0 before it has heard the controller;
  // the controller rejects it (it answers no challenge) and announces its challenge with a hello;
  // the plant re-publishes state 0 with the challenge, and the run starts (docs/SECURITY.md).
  plant::FillState(plant::StateOf(plant), filter, 0, flags, s.measure_timing ? WallUs() : 0, 0, state);
  log.Write(state_ch, state, s.measure_timing ? state.publish_wall_utime : state.utime);
  metrics.OnState(wire::ViewOf(state), 0);
  if (node.OnMessage(state) != control::StateEvent::kRejected || !node.receiver().last_wrong_challenge()) {
    throw std::logic_error("controller accepted a state that answers no challenge");
  }
  node.Hello(nullptr);
  log.Write(cmd_ch, node.hello_msg(), stamp(state.utime));
  if (filter.Offer(wire::ViewOf(node.hello_msg()), plant.time()) != plant::RejectReason::kNone) {
    throw std::logic_error("plant rejected the controller's hello");
  }
  flags |= lvi::joint_state_t::FLAG_REPUBLISHED;
  for (int64_t k = 0;; ++k) {
    plant::FillState(plant::StateOf(plant), filter, k, flags, s.measure_timing ? WallUs() : 0, 0, state);
    // Task time of this tick: the plant's time (the first state's is 0).
    while (next_target < s.targets.size() && s.targets[next_target].t <= plant.time() + 1e-9) {
      ctl.SubmitTarget(s.targets[next_target++].target, plan.scenario.frame.c_str());
    }
    log.Write(state_ch, state, s.measure_timing ? state.publish_wall_utime : state.utime);
    metrics.OnState(wire::ViewOf(state), 0);
    if (k == plan.steps) break;  // the final state is published, not answered

    if (!Answer(node, node.OnMessage(state), nullptr)) {
      throw std::logic_error("controller rejected the plant's state seq " + std::to_string(k) + " (" +
                             std::to_string(node.receiver().counters().rejected) + " rejected)");
    }
    const lvi::joint_command_t& cmd = node.command_msg();
    log.Write(cmd_ch, cmd, stamp(state.utime));
    metrics.OnCommand(wire::ViewOf(cmd), 0);
    log.Write(status_ch, node.status_msg(), stamp(state.utime));
    metrics.OnStatus(wire::ViewOf(node.status_msg()), 0);
    ++r.ticks;

    // The plant's side: the same checks as its adapter, then one step with the torque in force.
    const plant::RejectReason why = filter.Offer(wire::ViewOf(cmd), plant.time());
    if (why != plant::RejectReason::kNone) {
      throw std::logic_error(std::string("plant rejected command seq ") + std::to_string(cmd.seq) +
                             ": " + plant::ToString(why));
    }
    flags = FlagsOf(plant.Step(filter.tau()));
    ++r.plant_steps;
    progress.Maybe(plant.time(), r.ticks);
  }
  r.wall_s = Seconds(t0, SteadyClock::now());
  metrics.Finish();
  csv.Close();
  r.controller_rejected_states = node.receiver().counters().rejected;
  r.plant_rejected_commands = filter.counters().rejected;
  r.fallbacks = ctl.counters().fallbacks;
  if (log.errors() > 0) {
    throw std::runtime_error("event log: " + std::to_string(log.errors()) + " write errors");
  }
}

// The node on the plant loop's lcm::LCM (memq:// delivers on the publishing instance): answers
// every state inside the loop's handle(), publishing on the same instance. Never throws through
// LCM's callback.
class MemqController final : public Publisher {
 public:
  // Answers states with seq < answer_below (the final state is published, not answered,
  // as in kDirect).
  MemqController(lcm::LCM& lcm, control::ControllerNode& node, Progress& progress, int64_t answer_below)
      : lcm_(lcm), node_(node), progress_(progress), answer_below_(answer_below) {
    sub_ = lcm_.subscribe(lvi::kStateChannel, &MemqController::OnState, this);
  }
  ~MemqController() override { lcm_.unsubscribe(sub_); }
  MemqController(const MemqController&) = delete;
  MemqController& operator=(const MemqController&) = delete;

  int Publish(const std::string& channel, const uint8_t* data, int len) override {
    return lcm_.publish(channel, data, static_cast<unsigned int>(len));
  }
  int64_t handler_errors() const { return handler_errors_ + node_.counters().publish_errors; }
  int64_t decode_errors() const { return node_.receiver().malformed(); }

 private:
  void OnState(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
    try {
      const control::StateEvent e = node_.OnBytes(rbuf->data, static_cast<int>(rbuf->data_size));
      // The plant has not heard this controller's challenge yet: announce it (the lockstep
      // plant re-publishes its state at once with the challenge).
      if (node_.receiver().last_wrong_challenge()) node_.Hello(this);
      if (e == control::StateEvent::kDropped) return;
      const control::JointState& st = node_.receiver().state();
      if (st.seq < answer_below_) Answer(node_, e, this);
      progress_.Maybe(st.t, node_.counters().ticks);
    } catch (...) {
      ++handler_errors_;
    }
  }

  lcm::LCM& lcm_;
  control::ControllerNode& node_;
  Progress& progress_;
  int64_t answer_below_;
  lcm::Subscription* sub_ = nullptr;
  int64_t handler_errors_ = 0;
};

void RunMemq(const Plan& plan, const SimSettings& s, control::Controller& ctl,
             plant::BulletPlant& plant, const model::Model& plant_model, RunMetrics& metrics,
             SimResult& r) {
  lcm::LCM lcm("memq://");
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at 'memq://'");
  plant::CommandFilter filter(plant.nq(), SimFilterSettings());
  control::ControllerNode node(ctl, SimNodeOptions(s));
  LoggerSettings ls;
  ls.event_log_path = s.event_log_path;
  ls.csv_path = s.csv_path;
  Logger logger(lcm, metrics, ls);
  Progress progress{s, metrics, SteadyClock::now()};
  MemqController controller(lcm, node, progress, plan.steps);

  plant::LoopSettings loop;
  loop.mode = plant::LoopMode::kLockstep;
  loop.republish_timeout = s.republish_timeout;
  loop.max_steps = plan.steps;
  std::atomic<bool> stop{false};
  const auto t0 = SteadyClock::now();
  // The wall-time guard: a thread that raises `stop` (the loop checks it every iteration).
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::thread guard;
  if (s.wall_timeout > 0.0) {
    guard = std::thread([&] {
      std::unique_lock<std::mutex> lock(mu);
      if (!cv.wait_for(lock, std::chrono::duration<double>(s.wall_timeout), [&] { return done; })) {
        stop.store(true);
      }
    });
  }
  const plant::LoopCounters c = plant::RunPlantLoop(lcm, plant, plant_model, filter, loop, stop);
  if (guard.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mu);
      done = true;
    }
    cv.notify_all();
    guard.join();
  }
  // Deliver whatever is still queued (the last state's answer, statuses) to the logger.
  for (int i = 0; i < 1000 && lcm.handleTimeout(0) > 0; ++i) {
  }
  r.wall_s = Seconds(t0, SteadyClock::now());
  logger.Finish();
  r.ticks = node.counters().ticks;
  r.plant_steps = c.steps;
  r.controller_rejected_states = node.receiver().counters().rejected;
  r.plant_rejected_commands = c.filter.rejected;
  r.fallbacks = ctl.counters().fallbacks;
  r.handler_errors = controller.handler_errors() + controller.decode_errors() + logger.handler_errors() +
                     c.handler_errors;
  if (logger.event_log_errors() > 0) {
    throw std::runtime_error("event log: " + std::to_string(logger.event_log_errors()) +
                             " write errors");
  }
}

}  // namespace

const char* ToString(SimTransport t) {
  switch (t) {
    case SimTransport::kDirect: return "direct";
    case SimTransport::kMemq: return "memq";
  }
  return "unknown";
}

SimTransport ParseSimTransport(const std::string& name) {
  if (name == "direct") return SimTransport::kDirect;
  if (name == "memq") return SimTransport::kMemq;
  throw std::invalid_argument("unknown transport '" + name + "' (expected direct or memq)");
}

bool SimTransportAvailable(SimTransport /*t*/) { return true; }

SimResult RunSim(const control::Scenario& scenario, const SimSettings& settings) {
  const Plan plan = MakePlan(scenario, settings);
  if (!SimTransportAvailable(settings.transport)) {
    throw std::invalid_argument(std::string("transport '") + ToString(settings.transport) +
                                "' is not available in this build (needs lvi_plant_lcm)");
  }
  control::Controller ctl(plan.scenario);
  // The physical arm: the URDF's own limits (the scenario's overrides are the controller's).
  const model::Model plant_model = model::LoadUrdfFile(plan.scenario.urdf);
  if (plant_model.nq != ctl.num_joints()) {
    throw std::invalid_argument("plant model: expected " + std::to_string(ctl.num_joints()) +
                                " joints, got " + std::to_string(plant_model.nq));
  }
  plant::PlantSettings ps = settings.plant;
  ps.dt = 1.0 / plan.rate_hz;
  plant::BulletPlant plant(plant_model, ps);
  plant.Reset(Q0Of(plan.scenario, plant_model.nq), Eigen::VectorXd::Zero(plant_model.nq));

  MetricsSettings ms = settings.metrics;
  ms.rate_hz = plan.rate_hz;
  RunMetrics metrics(LimitsOf(plant_model), ms);

  if (settings.row_sink && settings.transport != SimTransport::kDirect) {
    throw std::invalid_argument("row_sink: only with the direct transport");
  }
  if (!settings.targets.empty() && settings.transport != SimTransport::kDirect) {
    throw std::invalid_argument("targets: only with the direct transport");
  }
  if (!settings.targets.empty() && plan.scenario.path != control::Scenario::Path::kTargets) {
    throw std::invalid_argument("targets: scenario " + plan.scenario.name + " has no [targets] table");
  }
  SimResult r;
  r.planned_steps = plan.steps;
  if (settings.transport == SimTransport::kDirect) {
    RunDirect(plan, settings, ctl, plant, metrics, r);
  } else {
    RunMemq(plan, settings, ctl, plant, plant_model, metrics, r);
  }

  r.completed = r.ticks == plan.steps && r.plant_steps == plan.steps && !metrics.diverged();
  RunInfo info;
  info.scenario = plan.scenario.name;
  info.scheme = plan.scenario.scheme;
  info.mode = "sim";
  info.rate_hz = plan.rate_hz;
  info.completed = r.completed;
  r.summary = metrics.Summary(info);
  r.summary["sim"] = {{"transport", ToString(settings.transport)},
                      {"planned_steps", plan.steps},
                      {"plant_steps", r.plant_steps},
                      {"wall_s", r.wall_s},
                      {"realtime_factor", r.wall_s > 0.0 ? plant.time() / r.wall_s : 0.0},
                      {"fallbacks", r.fallbacks},
                      {"controller_rejected_states", r.controller_rejected_states},
                      {"plant_rejected_commands", r.plant_rejected_commands},
                      {"handler_errors", r.handler_errors},
                      {"measure_timing", settings.measure_timing},
                      {"session_id", settings.session_id}};
  if (plan.scenario.path == control::Scenario::Path::kTargets) {
    r.summary["targets"] = control::TargetCountsJson(ctl.counters(), control::NodeTargetCounters());
  }
  return r;
}

SimResult RunSimFile(const std::string& scenario_path, const SimSettings& settings) {
  return RunSim(control::LoadScenarioFile(scenario_path), settings);
}

std::string SummaryLine(const nlohmann::json& j) {
  auto num = [](const nlohmann::json& v) {
    if (v.is_null()) return std::string("n/a");
    std::ostringstream o;
    o.precision(3);
    o << v.get<double>();
    return o.str();
  };
  const auto& lv = j["limit_violations"];
  double tau_max = 0.0;
  for (const auto& v : j["max_abs_torque_nm"]) tau_max = std::max(tau_max, v.get<double>());
  std::ostringstream o;
  o << "scheme=" << j["scheme"].get<std::string>() << " completed=" << (j["completed"].get<bool>() ? "yes" : "no")
    << " ticks=" << j["ticks"].get<int64_t>() << " ee_error_max_m=" << num(j["ee_error_max_m"])
    << " ee_error_rms_m=" << num(j["ee_error_rms_m"]) << " violations(p/v/a/t)="
    << lv["position"].get<int64_t>() << "/" << lv["velocity"].get<int64_t>() << "/"
    << lv["acceleration"].get<int64_t>() << "/" << lv["torque"].get<int64_t>()
    << " max_abs_torque_nm=" << num(nlohmann::json(tau_max))
    << " diverged=" << (j["diverged"].get<bool>() ? "yes" : "no")
    << " solver=" << j["solver_status_counts"].dump()
    << " iterations_p50/max=" << num(j["solver_iterations"]["p50"]) << "/"
    << num(j["solver_iterations"]["max"]) << " kkt_max=" << num(j["kkt_residual_max"]);
  return o.str();
}

}  // namespace lvi::tools
