#include "plant/plant_config.h"

#include <cmath>
#include <set>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

#include "common/cli/parse_list.h"
#include "common/config/toml_reader.h"
#include "common/loop/cpu_latency.h"
#include "common/paths/paths.h"
#include "lvi/channels.h"


namespace lvi::plant {
namespace {

using Reader = config::TomlReader;

[[noreturn]] void ThrowConfigError(const std::string& message) { throw ConfigError(message); }

Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

LoopMode ParseMode(const std::string& s, const std::string& where) {
  LoopMode m = LoopMode::kLockstep;
  if (ParseLoopMode(s, &m)) return m;
  throw ConfigError(where + ": expected \"lockstep\" or \"realtime\", got \"" + s + "\"");
}

void Apply(const toml::table& root, const Reader& r, PlantConfig& cfg) {
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key == "urdf") {
      cfg.urdf = r.String(node, key);
    } else if (key == "plant") {
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "dt") cfg.plant.dt = r.Positive(n, name);
        else if (s == "substeps") cfg.plant.substeps = static_cast<int>(r.Integer(n, name, 1, 10000));
        else if (s == "gravity") cfg.plant.gravity = r.Bool(n, name);
        else if (s == "rotor_inertia") cfg.plant.rotor_inertia = r.Bool(n, name);
        else if (s == "position_limits") cfg.plant.position_limits = r.Bool(n, name);
        else if (s == "torque_saturation") cfg.plant.torque_saturation = r.Bool(n, name);
        else if (s == "friction") cfg.plant.friction = r.Bool(n, name);
        else if (s == "coulomb_smoothing") cfg.plant.coulomb_smoothing = r.Positive(n, name);
        else if (s == "solver_iterations") cfg.plant.solver_iterations = static_cast<int>(r.Integer(n, name, 1, 100000));
        else if (s == "limit_erp") cfg.plant.limit_erp = r.NonNegative(n, name);
        else r.Unknown(name);
      }
    } else if (key == "start") {
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "q") cfg.q0 = ToVector(r.Numbers(n, name));
        else if (s == "qd") cfg.qd0 = ToVector(r.Numbers(n, name));
        else r.Unknown(name);
      }
    } else if (key == "loop") {
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "mode") cfg.loop.mode = ParseMode(r.String(n, name), r.Where(name));
        else if (s == "republish_timeout") cfg.loop.republish_timeout = r.Positive(n, name);
        else if (s == "max_steps") cfg.loop.max_steps = r.Integer(n, name, 0, INT64_MAX);
        else if (s == "duration") cfg.loop.duration = r.NonNegative(n, name);
        else if (s == "log_interval") cfg.loop.log_interval = r.NonNegative(n, name);
        else r.Unknown(name);
      }
    } else if (key == "watchdog") {
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "timeout") cfg.filter.watchdog_timeout = r.Positive(n, name);
        else if (s == "hold_damping") r.Fail(name, "no longer used: the hold is the [safe_stop] table (docs/PLANT.md)");
        else r.Unknown(name);
      }
    } else if (key == "safe_stop") {
      SafeStopSettings& st = cfg.loop.safe_stop;
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "synchronized") st.synchronized = r.Bool(n, name);
        else if (s == "decel_scale") {
          st.decel_scale = r.Positive(n, name);
          if (st.decel_scale > 1.0) r.Fail(name, "expected a value in (0, 1], got " + Reader::Format(st.decel_scale));
        }
        else if (s == "kp") st.kp = r.NonNegative(n, name);
        else if (s == "kd") st.kd = r.NonNegative(n, name);
        else if (s == "standstill_velocity") st.standstill_velocity = r.Positive(n, name);
        else if (s == "standstill_time") st.standstill_time = r.NonNegative(n, name);
        else r.Unknown(name);
      }
    } else if (key == "lcm") {
      for (const auto& [k2, n] : r.Table(node, key)) {
        const std::string name = key + "." + std::string(k2.str());
        const std::string s(k2.str());
        if (s == "url") cfg.lcm_url = r.String(n, name);
        else if (s == "state_channel") cfg.loop.state_channel = r.String(n, name);
        else if (s == "command_channel") cfg.loop.command_channel = r.String(n, name);
        else r.Unknown(name);
      }
    } else {
      r.Unknown(key, "urdf, plant, start, loop, watchdog, safe_stop, lcm");
    }
  }
}

Eigen::VectorXd ParseList(const std::string& text, const std::string& flag) {
  try {
    return ToVector(cli::ParseList(text, flag));
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

}  // namespace

void LoadConfigString(const std::string& toml_text, const std::string& label, PlantConfig& cfg) {
  const Reader r("config", label, ThrowConfigError);
  Apply(r.Parse(toml_text), r, cfg);
}

void LoadConfigFile(const std::string& path, PlantConfig& cfg) {
  const Reader r("config", path, ThrowConfigError);
  Apply(r.ParseFile(path), r, cfg);
}

std::string UrdfPath(const PlantConfig& cfg) { return cfg.urdf.empty() ? paths::DefaultUrdf() : paths::ResolveData(cfg.urdf); }

bool ParseCommandLine(int argc, char** argv, PlantConfig& cfg) {
  CLI::App app{"lvi_plant: the Bullet plant of the arm in a URDF (PUMA560 by default) over LCM (lockstep or real time)"};
  std::string config, mode, q0, qd0, urdf, url, state_ch, cmd_ch, key_file, transport;
  bool insecure = false, lock_memory = false;
  double dt = 0, rate = 0, duration = -1, watchdog = 0, republish = 0, spin_us = 0;
  int substeps = 0, cpu_latency_us = -1;
  int64_t max_steps = -1;
  bool friction = false, no_limits = false, no_rotor = false, no_saturation = false;
  app.add_option("--config", config, "TOML config file (see config/plant.toml)");
  app.add_option("--urdf", urdf, "robot URDF (default: models/puma560/puma560.urdf of the data directory, docs/RUNNING.md)");
  app.add_option("--lcm-url", url, "LCM URL (default: LCM_DEFAULT_URL or LCM's default)");
  app.add_option("--transport", transport,
                 "auto (default): udpm:// URLs on lvictl's own udpm socket (bound to the group, "
                 "fragments refused, docs/SECURITY.md), others on the LCM library; udpm; lcm")
      ->check(CLI::IsMember({"auto", "udpm", "lcm"}));
  app.add_option("--key-file", key_file,
                 "message-authentication key (32 bytes, mode 0600; lvi_keygen makes one); "
                 "required unless --insecure")
      ->envname("LVI_KEY_FILE");
  app.add_flag("--insecure", insecure, "run without a key: sign and verify nothing (a warning)");
  app.add_option("--state-channel", state_ch, std::string("state channel (default ") + kStateChannel + ")");
  app.add_option("--command-channel", cmd_ch, std::string("command channel (default ") + kCommandChannel + ")");
  app.add_option("--mode", mode, "lockstep or realtime (default lockstep)");
  app.add_option("--dt", dt, "step, s (default 0.001)");
  app.add_option("--rate", rate, "step rate, Hz (sets dt = 1/rate)");
  app.add_option("--substeps", substeps, "Bullet substeps per step (default 1)");
  app.add_option("--q0", q0, "start positions, rad, comma-separated (default: [start] q, else q = 0 clamped into the joint limits)");
  app.add_option("--qd0", qd0, "start velocities, rad/s, comma-separated");
  app.add_option("--max-steps", max_steps, "stop after this many steps (0 = no limit)");
  app.add_option("--duration", duration, "stop after this much simulated time, s (0 = no limit)");
  app.add_option("--watchdog-timeout", watchdog, "safe mode after this long without a valid command, s (default 0.02)");
  app.add_option("--republish-timeout", republish, "lockstep: re-publish the state after this long, s (default 0.05)");
  app.add_option("--spin-us", spin_us, "realtime: sleep until this long before each step is due, then poll the clock until it is "
                 "(the step starts on time, not a timer wake-up after it; CPU time, at most half the period; default 0: sleep)");
  app.add_flag("--mlockall", lock_memory,
               "lock all memory (mlockall MCL_CURRENT | MCL_FUTURE) and prefault the stack before the loop: "
               "no page faults in it (a one-line warning where the kernel refuses)");
  app.add_option("--cpu-latency-us", cpu_latency_us,
                 "hold the kernel's PM QoS CPU-latency request (/dev/cpu_dma_latency, as cyclictest does) at this "
                 "many us (0 .. 1000000) while running, so that idle CPUs do not enter deeper idle states (they "
                 "poll: power, heat); needs root, else a one-line warning (default: none; tools/launch.sh passes "
                 "0 in real time)");
  app.add_flag("--friction", friction, "enable motor viscous and Coulomb friction");
  app.add_flag("--no-limits", no_limits, "disable the hard position stops");
  app.add_flag("--no-rotor-inertia", no_rotor, "drop the rotor inertia (for experiments)");
  app.add_flag("--no-saturation", no_saturation, "do not clamp torques at the effort limits");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return false;
  } catch (const CLI::ParseError& e) {
    throw ConfigError(std::string(e.what()));
  }
  if (!config.empty()) LoadConfigFile(config, cfg);
  if (!urdf.empty()) cfg.urdf = urdf;
  if (!url.empty()) cfg.lcm_url = url;
  if (!transport.empty()) cfg.transport = transport;
  cfg.key_file = key_file;
  cfg.insecure = insecure;
  if (lock_memory) cfg.lock_memory = true;
  if (app.count("--cpu-latency-us") > 0) {
    if (cpu_latency_us < 0 || cpu_latency_us > loop::kCpuLatencyMaxUs) {
      throw ConfigError("--cpu-latency-us: expected a whole number of us in [0, " +
                        std::to_string(loop::kCpuLatencyMaxUs) + "], got " + std::to_string(cpu_latency_us));
    }
    cfg.cpu_latency_us = cpu_latency_us;
  }
  if (!state_ch.empty()) cfg.loop.state_channel = state_ch;
  if (!cmd_ch.empty()) cfg.loop.command_channel = cmd_ch;
  if (!mode.empty()) cfg.loop.mode = ParseMode(mode, "--mode");
  if (app.count("--dt") > 0) {
    if (!(dt > 0.0) || !std::isfinite(dt)) throw ConfigError("--dt: expected a value > 0 s, got " + std::to_string(dt));
    cfg.plant.dt = dt;
  }
  if (app.count("--rate") > 0) {
    if (!(rate > 0.0) || !std::isfinite(rate)) throw ConfigError("--rate: expected a value > 0 Hz, got " + std::to_string(rate));
    cfg.plant.dt = 1.0 / rate;
  }
  if (app.count("--substeps") > 0) {
    if (substeps < 1) throw ConfigError("--substeps: expected an integer >= 1, got " + std::to_string(substeps));
    cfg.plant.substeps = substeps;
  }
  if (!q0.empty()) cfg.q0 = ParseList(q0, "--q0");
  if (!qd0.empty()) cfg.qd0 = ParseList(qd0, "--qd0");
  if (app.count("--max-steps") > 0) {
    if (max_steps < 0) throw ConfigError("--max-steps: expected an integer >= 0, got " + std::to_string(max_steps));
    cfg.loop.max_steps = max_steps;
  }
  if (app.count("--duration") > 0) {
    if (!(duration >= 0.0) || !std::isfinite(duration)) throw ConfigError("--duration: expected a value >= 0 s, got " + std::to_string(duration));
    cfg.loop.duration = duration;
  }
  if (app.count("--watchdog-timeout") > 0) {
    if (!(watchdog > 0.0) || !std::isfinite(watchdog)) throw ConfigError("--watchdog-timeout: expected a value > 0 s, got " + std::to_string(watchdog));
    cfg.filter.watchdog_timeout = watchdog;
  }
  if (app.count("--republish-timeout") > 0) {
    if (!(republish > 0.0) || !std::isfinite(republish)) throw ConfigError("--republish-timeout: expected a value > 0 s, got " + std::to_string(republish));
    cfg.loop.republish_timeout = republish;
  }
  if (app.count("--spin-us") > 0) {
    if (!(spin_us >= 0.0) || !std::isfinite(spin_us)) throw ConfigError("--spin-us: expected a value >= 0 us, got " + std::to_string(spin_us));
    cfg.loop.spin_s = spin_us * 1e-6;
  }
  if (friction) cfg.plant.friction = true;
  if (no_limits) cfg.plant.position_limits = false;
  if (no_rotor) cfg.plant.rotor_inertia = false;
  if (no_saturation) cfg.plant.torque_saturation = false;
  return true;
}

}  // namespace lvi::plant
