// lvi_sim: the controller and the Bullet plant in one process, in lockstep, as fast as possible.
// Prints the same summary JSON as lvi_logger (mode = "sim"); see docs/SIM.md.
// Exit status: 0 when every run completed (all ticks, not diverged), 1 when a run did not,
// 2 on bad flags, a bad scenario or any other error (one line on stderr).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/cli/run_main.h"
#include "common/paths/paths.h"
#include "controller/control/scenario.h"
#include "metrics/run_metrics.h"
#include "sim/sim_runner.h"

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string scenario = "scenarios/paper.toml";
  std::string scheme;
  double rate = 0.0;
  double until = 0.0;
  std::string out;
  std::string transport = "direct";
  bool json = false;
  bool quiet = false;
  bool all_schemes = false;
  bool no_timing = false;
  bool no_event_log = false;
  bool print_scenario = false;
  std::string targets;
};

// A scenario path as given, else under the data directory; a bare name is scenarios/<name>.toml.
std::string ResolveScenario(const std::string& path) { return lvi::paths::ResolveScenario(path); }

lvi::tools::SimSettings SettingsFor(const Options& o, const std::string& scheme, const std::string& out_dir) {
  lvi::tools::SimSettings s;
  s.scheme = scheme;
  s.rate_hz = o.rate;
  s.stop_time = o.until;
  s.transport = lvi::tools::ParseSimTransport(o.transport);
  s.measure_timing = !o.no_timing;
  if (!o.targets.empty()) s.targets = lvi::tools::ReadTargetsFile(o.targets);
  if (!out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw std::runtime_error("cannot create --out directory '" + out_dir + "': " + ec.message());
    s.csv_path = (fs::path(out_dir) / "ticks.csv").string();
    if (!o.no_event_log) s.event_log_path = (fs::path(out_dir) / "events.lcmlog").string();
  }
  if (!o.quiet) {
    const std::string label = scheme.empty() ? std::string() : scheme + " ";
    s.progress = [label](const lvi::tools::SimProgress& p) {
      std::fprintf(stderr, "lvi_sim: %st=%.3f s ticks=%lld ee_error_max=%.3g m wall=%.2f s%s\n",
                   label.c_str(), p.sim_time_s, static_cast<long long>(p.ticks), p.ee_error_max_m,
                   p.wall_s, p.diverged ? " DIVERGED" : "");
    };
  }
  return s;
}

// --print-scenario: the values other programs need to start a run of this scenario, read by the
// same parser as the controller's (tools/launch.sh reads nothing of a scenario itself). One
// `key=value` line each; q0 comma-separated in rad (empty when the scenario sets none), the URDF
// as the absolute path the controller resolves, numbers to full precision (%.17g).
void PrintScenario(lvi::control::Scenario sc, const Options& o) {
  if (!o.scheme.empty()) {
    if (!lvi::control::IsKnownScheme(o.scheme)) {
      throw std::invalid_argument("--scheme: " + lvi::control::UnknownSchemeMessage(o.scheme));
    }
    sc.scheme = o.scheme;
  }
  if (o.rate > 0.0) sc.rate_hz = o.rate;
  auto number = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  std::string q0;
  for (std::size_t i = 0; i < sc.q0.size(); ++i) q0 += (i ? "," : "") + number(sc.q0[i]);
  const std::string urdf = sc.urdf.empty() ? std::string() : fs::absolute(sc.urdf).lexically_normal().string();
  std::cout << "name=" << sc.name << "\n"
            << "source=" << sc.source_path << "\n"
            << "urdf=" << urdf << "\n"
            << "frame=" << sc.frame << "\n"
            << "task_type=" << sc.task_type << "\n"
            << "scheme=" << sc.scheme << "\n"
            << "duration=" << number(sc.duration) << "\n"
            << "hold=" << number(sc.hold) << "\n"
            << "rate_hz=" << number(sc.rate_hz) << "\n"
            << "q0=" << q0 << "\n";
}

int Run(const Options& o) {
  const lvi::control::Scenario scenario = lvi::control::LoadScenarioFile(ResolveScenario(o.scenario));
  if (o.print_scenario) {
    PrintScenario(scenario, o);
    return 0;
  }
  std::vector<std::string> schemes;
  if (o.all_schemes) {
    if (!o.scheme.empty()) throw std::invalid_argument("--scheme and --all-schemes exclude each other");
    for (const char* k : lvi::control::kSchemeNames) schemes.emplace_back(k);
  } else {
    schemes.push_back(o.scheme);  // "" = the scenario's
  }
  // Check every flag before the first run starts.
  for (const auto& s : schemes) {
    if (!s.empty() && !lvi::control::IsKnownScheme(s)) {
      throw std::invalid_argument("--scheme: " + lvi::control::UnknownSchemeMessage(s));
    }
  }
  bool all_completed = true;
  for (const auto& scheme : schemes) {
    const std::string out_dir =
        o.out.empty() ? std::string() : (o.all_schemes ? (fs::path(o.out) / scheme).string() : o.out);
    const lvi::tools::SimResult r = lvi::tools::RunSim(scenario, SettingsFor(o, scheme, out_dir));
    if (!out_dir.empty()) lvi::tools::WriteJsonFile((fs::path(out_dir) / "summary.json").string(), r.summary);
    all_completed = all_completed && r.completed;
    if (o.json) {
      // One object per run, one line each (JSON Lines when sweeping).
      std::cout << r.summary.dump(o.all_schemes ? -1 : 2) << "\n";
    } else {
      std::cout << "lvi_sim: scenario=" << scenario.name << " " << lvi::tools::SummaryLine(r.summary)
                << " wall_s=" << r.wall_s << "\n";
    }
    std::cout.flush();
  }
  return all_completed ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"lvi_sim: the controller core and the Bullet plant core in one process, in lockstep, "
               "as fast as possible; prints the logger's summary (mode = sim). Exit 0 = completed, "
               "1 = a run did not complete, 2 = error.", "lvi_sim"};
  app.add_option("--scenario", o.scenario,
                 "scenario TOML; a relative path is tried in the working directory, then the repository")
      ->capture_default_str();
  app.add_option("--scheme", o.scheme, "redundancy-resolution scheme (default: the scenario's): " +
                 lvi::control::SchemeNameList());
  app.add_option("--rate", o.rate, "control rate and plant step rate, Hz (default: the scenario's)");
  app.add_option("--until", o.until, "stop after this much plant time, s (default: duration + hold)");
  app.add_option("--out", o.out, "output directory: summary.json, ticks.csv, events.lcmlog "
                 "(with --all-schemes one sub-directory per scheme)");
  app.add_option("--transport", o.transport, "direct (function calls) or memq (the LCM adapters over memq://)")
      ->capture_default_str();
  app.add_option("--targets", o.targets, "[targets] scenarios: a target list (t_s, x, y, z[, max_speed, "
                 "max_acceleration[, rx, ry, rz]] per line, sim/targets_file.h), each submitted at its task time; direct transport");
  app.add_flag("--json", o.json, "print the summary JSON on stdout (one line per scheme with --all-schemes)");
  app.add_flag("--all-schemes", o.all_schemes, "run every scheme (the five QP ones and the conventional ones)");
  app.add_flag("--no-timing", o.no_timing, "do not read the clock inside the loop: timing fields are 0 and the "
               "outputs are bit-identical between runs (direct transport)");
  app.add_flag("--no-event-log", o.no_event_log, "with --out: do not write events.lcmlog");
  app.add_flag("--quiet", o.quiet, "no progress lines on stderr");
  app.add_flag("--print-scenario", o.print_scenario,
               "print the scenario's run settings (name, source, urdf, frame, task_type, scheme, duration, hold, "
               "rate_hz, q0) as key=value lines, after --scheme and --rate, and exit; runs nothing");
  return lvi::cli::RunMain(app, argc, argv, [&] { return Run(o); });
}
