// A minimal robot-side bridge (docs/HARDWARE.md, "Your own robot"): it stands where lvi_plant
// stands, between lvi_controller and a robot, over the installed lvictl package only.
//
// The rules are not in this file: commands are checked (MAC, layout, joint count, NaN/Inf,
// plant run, session, seq), the watchdog runs and states are filled and signed by the plant's
// own robot-side code, lvictl::lvi_robot_side (plant/plant_lcm.h, plant/command_filter.h), and
// the controlled stop is the plant's SafeStop (plant/safe_stop.h). This file is only what a
// bridge must supply itself: the robot's I/O (here the simulated arm of examples/sim_robot.h),
// the 1 kHz loop on CLOCK_MONOTONIC, and the transport (one lcm::LCM).
//
// Each period: handle the commands that arrived (at most 256), run the watchdog, take the torque
// in force (the newest accepted command, or the controlled stop's in MODE_WAITING/MODE_SAFE),
// write it to the drives (minus g(q) with --drive-gravity-comp: drives that add gravity
// themselves), read the robot, publish the signed state.
//
// On SIGINT/SIGTERM or after --duration it prints one JSON line of counters on stdout and exits 0.
// Bad flags or files: one line on stderr, exit 2.
#include <signal.h>
#include <sodium.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <lcm/lcm-cpp.hpp>

#include "lvi/channels.h"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "model/arm_model.h"
#include "plant/command_filter.h"
#include "plant/plant_lcm.h"
#include "plant/safe_stop.h"
#include "sim_robot.h"

namespace {

constexpr const char* kUsage =
    "usage: bridge --urdf FILE --q0 Q1,...,Qn (--key-file FILE | --insecure) [--lcm-url URL]\n"
    "              [--watchdog S] [--duration S] [--rate HZ] [--drive-gravity-comp]\n"
    "              [--state-channel NAME] [--command-channel NAME]\n"
    "  A robot-side bridge for lvi_controller over a simulated arm (the URDF's own dynamics).\n"
    "  --watchdog S          no valid command for S seconds -> controlled stop (default 0.02)\n"
    "  --duration S          stop after S seconds (default: until SIGINT/SIGTERM)\n"
    "  --rate HZ             robot period 1/HZ (default 1000)\n"
    "  --drive-gravity-comp  the simulated drives add g(q) themselves; the bridge sends tau - g(q)\n";

struct Options {
  std::string urdf, key_file, lcm_url;
  std::string state_channel = lvi::kStateChannel, command_channel = lvi::kCommandChannel;
  std::vector<double> q0;
  bool insecure = false, drive_gravity_comp = false;
  double watchdog = 0.020, duration = 0.0, rate = 1000.0;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double ParseNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v)) throw UsageError(flag + ": not a number: " + text);
  return v;
}

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--urdf") o.urdf = value();
    else if (a == "--key-file") o.key_file = value();
    else if (a == "--insecure") o.insecure = true;
    else if (a == "--lcm-url") o.lcm_url = value();
    else if (a == "--state-channel") o.state_channel = value();
    else if (a == "--command-channel") o.command_channel = value();
    else if (a == "--drive-gravity-comp") o.drive_gravity_comp = true;
    else if (a == "--watchdog") o.watchdog = ParseNumber(a, value());
    else if (a == "--duration") o.duration = ParseNumber(a, value());
    else if (a == "--rate") o.rate = ParseNumber(a, value());
    else if (a == "--q0") {
      std::stringstream ss(value());
      for (std::string item; std::getline(ss, item, ',');) o.q0.push_back(ParseNumber("--q0", item));
    } else {
      throw UsageError("unknown argument '" + a + "'");
    }
  }
  if (o.urdf.empty() || o.q0.empty()) throw UsageError("--urdf and --q0 are required");
  if (!(o.watchdog > 0.0) || o.duration < 0.0 || !(o.rate >= 1.0 && o.rate <= 10000.0)) {
    throw UsageError("--watchdog must be > 0, --duration >= 0, --rate in [1, 10000]");
  }
  return o;
}

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

double MonotonicS() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
int64_t WallUs() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000 + t.tv_nsec / 1000;
}
void SleepUntil(double t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t);
  ts.tv_nsec = static_cast<long>((t - static_cast<double>(ts.tv_sec)) * 1e9);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0 && !g_stop) {
  }
}

// A random positive plant-run id, as lvi_plant draws it: commands recorded in another run are void.
int64_t DrawPlantSession() {
  int64_t id = 0;
  while (id == 0) {
    randombytes_buf(&id, sizeof id);
    id &= INT64_MAX;
  }
  return id;
}

struct BridgeCounters {
  int64_t steps = 0, hold_steps = 0, standstill_steps = 0, late_cycles = 0;
  bool standstill = false;
};

int Run(const Options& o) {
  namespace plant = lvi::plant;
  const lvi::wire::Authenticator auth = lvi::wire::Authenticator::FromOptions(o.key_file, o.insecure);
  const lvi::model::Model model = lvi::model::LoadUrdfFile(o.urdf);
  if (static_cast<int>(o.q0.size()) != model.nq) {
    throw UsageError("--q0 has " + std::to_string(o.q0.size()) + " values, the arm has " +
                     std::to_string(model.nq) + " joints");
  }
  // After the inputs were checked, so that a bad one gives exactly one line.
  if (!auth.secure()) std::fprintf(stderr, "%s\n", lvi::wire::InsecureWarning("bridge").c_str());
  const double dt = 1.0 / o.rate;
  example::SimRobot robot(model, Eigen::Map<const Eigen::VectorXd>(o.q0.data(), model.nq), dt,
                          o.drive_gravity_comp);

  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("LCM: cannot open '" + o.lcm_url + "'");
  plant::FilterSettings fs;
  fs.watchdog_timeout = o.watchdog;
  fs.plant_session_id = DrawPlantSession();
  plant::CommandFilter filter(model.nq, fs);
  // Not a secret (every state carries it); printed for tests and logs.
  std::fprintf(stderr, "bridge: plant run id %lld, %d joints, %.0f Hz, watchdog %.3f s%s\n",
               static_cast<long long>(fs.plant_session_id), model.nq, o.rate, o.watchdog,
               o.drive_gravity_comp ? ", drives compensate gravity" : "");
  plant::PlantLcmAdapter link(lcm, model.nq, filter, auth, o.state_channel, o.command_channel);
  plant::SafeStop safe_stop(model, dt);
  Eigen::VectorXd sent = Eigen::VectorXd::Zero(model.nq);

  BridgeCounters c;
  int64_t seq = 0;
  const double t0 = MonotonicS();
  link.set_now(t0);
  link.PublishState(plant::RobotState{robot.time_us(), robot.q(), robot.qd(), robot.tau()}, seq, 0,
                    WallUs());
  double next = t0 + dt;
  while (!g_stop && !(o.duration > 0.0 && MonotonicS() - t0 >= o.duration)) {
    SleepUntil(next);
    const double now = MonotonicS();
    link.set_now(now);
    for (int k = 0; k < 256 && lcm.handleTimeout(0) > 0; ++k) {
    }
    // The torque in force: the controller's while its session is live, else the controlled stop.
    const plant::Mode mode = filter.Update(now);
    const Eigen::VectorXd* tau = &filter.tau();
    c.standstill = false;
    if (safe_stop.Step(mode, robot.q(), robot.qd())) {
      tau = &safe_stop.tau();
      ++c.hold_steps;
      c.standstill = safe_stop.standstill();
      if (c.standstill) ++c.standstill_steps;
    }
    // The robot's I/O: torques out (the drives add g(q) themselves with --drive-gravity-comp),
    // one period, the measured state in.
    sent = *tau;
    if (o.drive_gravity_comp) sent -= robot.Gravity();
    robot.Step(sent);
    ++c.steps;
    const int32_t flags = c.standstill ? lvi::joint_state_t::FLAG_STANDSTILL : 0;
    link.PublishState(plant::RobotState{robot.time_us(), robot.q(), robot.qd(), robot.tau()}, ++seq,
                      flags, WallUs());
    link.ClearFresh();
    next += dt;
    const double after = MonotonicS();
    if (after > next) {  // overrun: skip the missed periods, never burst to catch up
      const auto missed = static_cast<int64_t>(std::floor((after - next) / dt)) + 1;
      c.late_cycles += missed;
      next += static_cast<double>(missed) * dt;
    }
  }

  const plant::FilterCounters& f = filter.counters();
  const lvi::wire::AuthCounters& a = link.counters().auth;
  std::printf("{\"steps\": %lld, \"mode\": \"%s\", \"standstill\": %s, \"hold_steps\": %lld, "
              "\"standstill_steps\": %lld, \"late_cycles\": %lld, \"accepted\": %lld, "
              "\"rejected\": %lld, \"malformed\": %lld, \"authenticated\": %lld, "
              "\"unauthenticated\": %lld, \"watchdog_trips\": %lld, \"sessions\": %lld, "
              "\"drive_gravity_comp\": %s}\n",
              static_cast<long long>(c.steps), plant::ToString(filter.mode()),
              c.standstill ? "true" : "false", static_cast<long long>(c.hold_steps),
              static_cast<long long>(c.standstill_steps), static_cast<long long>(c.late_cycles),
              static_cast<long long>(f.accepted), static_cast<long long>(f.rejected),
              static_cast<long long>(f.malformed), static_cast<long long>(a.ok),
              static_cast<long long>(a.dropped()), static_cast<long long>(f.watchdog_trips),
              static_cast<long long>(f.sessions), o.drive_gravity_comp ? "true" : "false");
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::printf("%s", kUsage);
      return 0;
    }
  }
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  try {
    if (sodium_init() < 0) throw std::runtime_error("libsodium failed to initialise");
    return Run(Parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bridge: %s\n", e.what());
    return 2;
  }
}
