#pragma once
// The real controller loop (RunControlLoop) against the real plant loop (plant::RunPlantLoop) in
// one process over memq://: one lcm::LCM whose handle() the plant thread runs (memq:// delivers
// on the publishing instance), the controller on a MailboxTransport subscribed to it, wrapped in
// a TestTransport that can stall, gate or record.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "common/clock/clock.h"
#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/main/control_loop.h"
#include "controller/main/node_transport.h"
#include "lvi/channels.h"
#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_loop.h"

namespace lvi::test {

// The ticks a lockstep run of `duration_s` at `rate_hz` answers: states k = 0, 1, ... with plant
// time k * round(1e6 / rate) us (the plant adapter's utime) until the first with t >= duration
// (Controller::Finished), that one included.
inline int64_t ExpectedTicks(double duration_s, double rate_hz) {
  const int64_t dt_us = std::llround(1e6 / rate_hz);
  int64_t k = 0;
  while (static_cast<double>(k * dt_us) * 1e-6 < duration_s) ++k;
  return k + 1;
}

inline control::Scenario ShortScenario(double duration_s, double rate_hz) {
  control::Scenario sc = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  // The paper's line scaled so that its accelerations stay the paper's (length ~ duration^2):
  // a short task the arm can follow, not a 1.13 m line in a fraction of a second.
  const double k = duration_s / sc.duration;
  sc.line_delta *= k * k;
  sc.duration = duration_s;
  sc.hold = 0.0;
  sc.rate_hz = rate_hz;
  return sc;
}

// The plant in its own thread: RunPlantLoop on the shared lcm.
class PlantThread {
 public:
  PlantThread(lcm::LCM& lcm, const control::Scenario& sc, plant::LoopMode mode)
      : lcm_(lcm), model_(model::LoadUrdfFile(sc.urdf)), plant_(model_, Settings(sc)),
        filter_(model_.nq, Filter()) {
    plant_.Reset(Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), model_.nq), Eigen::VectorXd::Zero(model_.nq));
    loop_.mode = mode;
    // Long: a loaded machine must not make the plant re-publish (tests of it set it short).
    loop_.republish_timeout = 1.0;
  }
  ~PlantThread() { Stop(); }
  plant::LoopSettings& loop() { return loop_; }
  void Start() {
    thread_ = std::thread([this] { counters_ = plant::RunPlantLoop(lcm_, plant_, model_, filter_, loop_, stop_); });
  }
  // Lets the plant take the loop's last command (it answers a state, then the loop returns),
  // then stops it.
  void StopAfterLastCommand() {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    Stop();
  }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  void Join() {
    if (thread_.joinable()) thread_.join();
  }
  const plant::LoopCounters& counters() const { return counters_; }  // after Stop/Join

 private:
  static plant::PlantSettings Settings(const control::Scenario& sc) {
    plant::PlantSettings ps;
    ps.dt = 1.0 / sc.rate_hz;
    return ps;
  }
  static plant::FilterSettings Filter() {
    plant::FilterSettings fs;
    fs.plant_session_id = 7;
    return fs;
  }
  lcm::LCM& lcm_;
  model::Model model_;
  plant::BulletPlant plant_;
  plant::CommandFilter filter_;
  plant::LoopSettings loop_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  plant::LoopCounters counters_;
};

// A MailboxTransport with test hooks. Command publish times are recorded (preallocated).
class TestTransport final : public control::NodeTransport {
 public:
  explicit TestTransport(lcm::LCM& lcm) : inner_(lcm, lvi::kStateChannel) {
    command_ns.reserve(100000);
    state_ns.reserve(100000);
  }
  int Publish(const std::string& channel, const uint8_t* data, int len) override {
    if (channel == lvi::kCommandChannel) {
      ++commands;
      if (commands == stall_publish_at) std::this_thread::sleep_for(std::chrono::nanoseconds(stall_ns));
      if (commands == drop_publish_at) return 0;  // "sent", but lost
      if (command_ns.size() < command_ns.capacity()) command_ns.push_back(lvi::clock::MonotonicNs());
    }
    return inner_.Publish(channel, data, len);
  }
  control::RxResult Receive(int64_t until_ns, control::StateSink& sink) override {
    if (received == stall_receive_after && !stalled_) {
      stalled_ = true;
      std::this_thread::sleep_for(std::chrono::nanoseconds(stall_ns));
    }
    // After gate_after states, drop every state for gate_ns: no state reaches the loop then, and
    // each call returns at its own deadline with nothing, as a silent bus does, so the loop sees
    // the silence at its deadlines. (Blocking one call for the whole gate instead let the loop's
    // first look after it be a drain that could catch a state published right at the gate's
    // end: then it never saw the silence, and StatesResumingWithinTheGrace failed in CI.)
    if (received >= gate_after && gate_end_ns_ == 0) gate_end_ns_ = lvi::clock::MonotonicNs() + gate_ns;
    if (gate_end_ns_ > 0 && !gated_) {
      const int64_t end = std::min(until_ns, gate_end_ns_);
      Discard discard;
      while (lvi::clock::MonotonicNs() < end) inner_.Receive(end, discard);
      if (lvi::clock::MonotonicNs() < gate_end_ns_) return control::RxResult::kNothing;
      gated_ = true;
    }
    const control::RxResult r = inner_.Receive(until_ns, sink);
    if (r == control::RxResult::kMessage) {
      ++received;
      last_state_ns = lvi::clock::MonotonicNs();
      if (state_ns.size() < state_ns.capacity()) state_ns.push_back(last_state_ns);
    }
    return r;
  }

  int64_t commands = 0, received = 0;
  int64_t stall_publish_at = -1, stall_receive_after = -1, drop_publish_at = -1, gate_after = INT64_MAX;
  int64_t stall_ns = 0, gate_ns = 0;
  int64_t last_state_ns = 0;  // when the last state message was handed to the loop
  std::vector<int64_t> command_ns, state_ns;  // publish / hand-over times

 private:
  struct Discard final : control::StateSink {
    void OnStateBytes(const void*, int, int64_t, RxInfo) override {}
  };
  control::MailboxTransport inner_;
  bool stalled_ = false, gated_ = false;
  int64_t gate_end_ns_ = 0;  // when the gate (gate_after, gate_ns) ends; 0 before it starts
};

inline control::LoopOptions Options(control::LoopMode mode, double rate_hz, const std::atomic<bool>* stop) {
  control::LoopOptions o;
  o.mode = mode;
  o.rate_hz = rate_hz;
  o.quiet = true;
  o.stop = stop;
  o.state_channel = lvi::kStateChannel;
  o.command_channel = lvi::kCommandChannel;
  o.status_channel = lvi::kStatusChannel;
  o.startup_timeout_s = 5.0;
  return o;
}

}  // namespace lvi::test
