// Embedding the controller without the bus: Controller::Step (lvictl::lvi_control) inside the
// 1 kHz torque callback of the user's own robot loop, in the shape of libfranka's
// franka::Robot::control(callback): the robot calls the callback once per period with the
// measured state, applies the torques it returns, and stops when they say motion_finished.
// No LCM, no MAC, no session: the caller owns the robot and the loop (docs/HARDWARE.md,
// "Embedding Controller::Step").
//
// The robot here is examples/sim_robot.h (the model's own dynamics, semi-implicit Euler); a real
// one would be franka::Robot with franka::Torques. The run is the scenario's whole task; at the
// end one line reports it, and the exit status says whether it met the paper's bounds:
//   completed (Controller::Finished), max EE error <= 1e-4 m (the paper's tracking bound; the
//   error of the simulated arm's own q against the task's r_d(t), not of the state the
//   controller was fed), no fallback tick, and no heap allocation inside any callback (counted at
//   the malloc level: alloc_count.h).
// Usage: embed_step SCENARIO [--realtime]   (SCENARIO: a TOML file or a name in the data
// directory's scenarios/; --realtime paces the loop at the scenario's rate on CLOCK_MONOTONIC,
// otherwise it runs as fast as it computes). Exit 0 = pass, 1 = a bound broken, 2 = bad input.
#include <time.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <Eigen/Core>

#include "alloc_count.h"
#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "sim_robot.h"

namespace {

constexpr int kMaxJoints = 7;  // libfranka's arrays are std::array<double, 7>
constexpr double kPaperEeBound = 1e-4;  // m

// What the robot hands the callback each period (franka::RobotState's q, dq, time).
struct RobotState {
  std::array<double, kMaxJoints> q{};   // rad
  std::array<double, kMaxJoints> dq{};  // rad/s
  double time_s = 0.0;                  // since control() started
  int64_t seq = 0;                      // period count
};

// What the callback returns (franka::Torques): joint torques, N*m, and the end flag.
struct Torques {
  std::array<double, kMaxJoints> tau{};
  bool motion_finished = false;
};

// A robot with a libfranka-like control loop over the simulated arm.
class Robot {
 public:
  Robot(const lvi::model::Model& model, const Eigen::VectorXd& q0, double dt, bool realtime)
      : sim_(model, q0, dt), n_(model.nq), realtime_(realtime), sent_(Eigen::VectorXd::Zero(n_)) {}

  // Calls callback(state, period_s) every period until it returns motion_finished; applies its
  // torques for the period that follows. Returns the number of callbacks.
  template <class Callback>
  int64_t control(Callback&& callback) {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const long period_ns = static_cast<long>(sim_.dt() * 1e9 + 0.5);
    for (int64_t k = 0;; ++k) {
      RobotState s;
      for (int i = 0; i < n_; ++i) {
        s.q[static_cast<size_t>(i)] = sim_.q()[i];
        s.dq[static_cast<size_t>(i)] = sim_.qd()[i];
      }
      s.time_s = static_cast<double>(sim_.time_us()) * 1e-6;
      s.seq = k;
      const Torques t = callback(static_cast<const RobotState&>(s), sim_.dt());
      if (t.motion_finished) return k + 1;
      for (int i = 0; i < n_; ++i) sent_[i] = t.tau[static_cast<size_t>(i)];
      sim_.Step(sent_);
      if (realtime_) Pace(next, period_ns);
    }
  }

 private:
  static void Pace(timespec& next, long period_ns) {
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }

  example::SimRobot sim_;
  int n_;
  bool realtime_;
  Eigen::VectorXd sent_;
};

struct Tally {
  double max_ee_error = 0.0;
  int64_t fallbacks = 0;
  long allocations = 0;
};

int Run(const std::string& scenario_name, bool realtime) {
  const lvi::control::Scenario scenario = lvi::control::LoadScenarioFile(scenario_name);
  const lvi::model::Model model = lvi::control::LoadScenarioModel(scenario);
  if (model.nq > kMaxJoints) throw std::invalid_argument("more joints than " + std::to_string(kMaxJoints));
  lvi::control::Controller controller(model, scenario);
  const Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(scenario.q0.data(), model.nq);
  Robot robot(model, q0, 1.0 / scenario.rate_hz, realtime);

  // Everything the callback needs is allocated here, before the loop.
  lvi::control::JointState js;
  js.q = Eigen::VectorXd::Zero(model.nq);
  js.qd = Eigen::VectorXd::Zero(model.nq);
  Eigen::VectorXd js_true = Eigen::VectorXd::Zero(model.nq);  // the robot's q (the error's oracle)
  lvi::model::Data data(model);
  Tally tally;
  const int n = model.nq;
  const int64_t ticks = robot.control([&](const RobotState& s, double /*period_s*/) {
    example::ArmAllocCounter(true);
    for (int i = 0; i < n; ++i) {
      js.q[i] = s.q[static_cast<size_t>(i)];
      js.qd[i] = s.dq[static_cast<size_t>(i)];
      js_true[i] = s.q[static_cast<size_t>(i)];
    }
    js.t = s.time_s;
    js.seq = s.seq;
    Torques out;
    if (controller.Finished(s.time_s)) {
      out.motion_finished = true;
    } else {
      const lvi::control::Command& cmd = controller.Step(js, s.time_s);
      for (int i = 0; i < n; ++i) out.tau[static_cast<size_t>(i)] = cmd.tau[i];
      // The error of the arm itself, not of the state the controller was given: r_d(t) against
      // the end point at the robot's own q this period.
      lvi::model::ComputeKinematics(model, data, controller.frame_id(), js_true);
      const double e = (cmd.status.ee_reference - data.p).norm();
      if (e > tally.max_ee_error) tally.max_ee_error = e;
      if (cmd.status.fallback) ++tally.fallbacks;
    }
    example::ArmAllocCounter(false);
    tally.allocations += example::AllocCount();
    return out;
  });

  const bool counted = example::MallocIsInterposed();
  const bool ok = tally.max_ee_error <= kPaperEeBound && tally.fallbacks == 0 &&
                  tally.allocations == 0 && counted && ticks > 1;
  std::printf("embed_step: scenario=%s scheme=%s ticks=%lld completed=yes max_ee_error_m=%.4g "
              "(bound %.0e) fallbacks=%lld callback_allocations=%ld (malloc counted: %s) -> %s\n",
              scenario.name.c_str(), controller.scheme().c_str(), static_cast<long long>(ticks),
              tally.max_ee_error, kPaperEeBound, static_cast<long long>(tally.fallbacks),
              tally.allocations, counted ? "yes" : "NO", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  bool realtime = false;
  std::string scenario;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("usage: embed_step SCENARIO [--realtime]\n"
                  "  Controller::Step in a libfranka-style 1 kHz torque callback over a simulated arm;\n"
                  "  runs the scenario's task; exit 0 when it completes within 1e-4 m EE error, with\n"
                  "  no fallback and no heap allocation in the callback.\n");
      return 0;
    }
    if (a == "--realtime") {
      realtime = true;
    } else if (scenario.empty() && a.rfind("--", 0) != 0) {
      scenario = a;
    } else {
      std::fprintf(stderr, "embed_step: unexpected argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (scenario.empty()) {
    std::fprintf(stderr, "embed_step: no scenario given (see --help)\n");
    return 2;
  }
  try {
    return Run(scenario, realtime);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embed_step: %s\n", e.what());
    return 2;
  }
}
