// Safe stop after a controller kill, measured in process (tests/plant/kill_stop_run.h): the
// controller core runs the scenario against the Bullet plant core and falls silent at the step of
// highest joint speed; the plant's watchdog and hold law take over. Prints one table per scheme
// (markdown) and, with --json, one JSON object per scheme on a line.
//
// Usage: safe_stop_bench [--scenario FILE] [--scheme S | --all-schemes] [--law stop|damping]
//                        [--synchronized] [--cut-time T] [--json]
//        safe_stop_bench --timing [--runs R] [--steps N]   (wall time of SafeStop::Step per call)
//        safe_stop_bench --friction-check                   (friction chatter of the plant)
// Bad input: one line on stderr, exit status 2.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "controller/control/scenario.h"
#include "tests/plant/kill_stop_run.h"

namespace {

using lvi::plant::testing::HoldLaw;
using lvi::plant::testing::KillStopResult;
using lvi::plant::testing::KillStopSettings;

std::vector<double> Vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// |q(t_trip + t) - q_engage| per joint from the trace (the previous session's "1.5 s" figure).
Eigen::VectorXd MotionAt(const KillStopResult& r, double t) {
  const double t_abs = static_cast<double>(r.trip_step) * r.dt + t;
  for (size_t i = 0; i < r.trace_t.size(); ++i) {
    if (r.trace_t[i] >= t_abs - 1e-9) return (r.trace_q[i] - r.q_engage).cwiseAbs();
  }
  return Eigen::VectorXd::Constant(r.n, std::numeric_limits<double>::quiet_NaN());
}

void PrintTable(const std::string& scheme, const KillStopResult& r, const lvi::model::Model& m) {
  const double dt = r.dt;
  std::printf("\nscheme %s: cut at t = %.3f s (joint %d fastest, %.4f rad/s); watchdog trip %.0f ms after the last command\n",
              scheme.c_str(), static_cast<double>(r.cut_step) * dt, r.peak_joint + 1,
              std::fabs(r.qd_cut[r.peak_joint]), static_cast<double>(r.trip_step - r.cut_step + 1) * dt * 1e3);
  if (r.standstill_step >= 0) {
    std::printf("standstill flag %.1f ms after the trip (%.1f ms after the cut); all |qd| <= band for good "
                "%.1f ms after the trip; reference braking %.1f ms\n",
                static_cast<double>(r.standstill_step - r.trip_step) * dt * 1e3,
                static_cast<double>(r.standstill_step - r.cut_step) * dt * 1e3,
                r.settled_step >= 0 ? static_cast<double>(r.settled_step - r.trip_step) * dt * 1e3 : std::numeric_limits<double>::quiet_NaN(),
                static_cast<double>(r.braking_steps) * dt * 1e3);
  } else {
    std::printf("no standstill within the run (%.1f s after the trip)\n",
                static_cast<double>(r.trace_t.size()) * dt - static_cast<double>(r.trip_step - r.cut_step) * dt);
  }
  std::printf("max |tau|/tau_max %.4f, max |qdd|/qdd_max %.4f (after the trip), non-finite steps %lld, "
              "standstill lost %lld steps\n",
              r.max_tau_ratio, r.max_qdd_ratio, static_cast<long long>(r.nonfinite),
              static_cast<long long>(r.standstill_lost_steps));
  const Eigen::VectorXd m15 = MotionAt(r, 1.5);
  const bool ss = r.standstill_step >= 0;
  std::printf("| joint | qd at trip (rad/s) | bound qd^2/(2 qdd_max) (rad) | stop distance from trip (rad) | "
              "from cut (rad) | motion trip to trip+1.5 s (rad) | drift next 10 s (rad) | qd at end (rad/s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < r.n; ++i) {
    const double v = r.qd_engage[i];
    char dist[32] = "-", from_cut[32] = "-", drift[32] = "-";
    if (ss) {
      std::snprintf(dist, sizeof dist, "%.3e", r.stop_distance[i]);
      std::snprintf(from_cut, sizeof from_cut, "%.3e", std::fabs(r.q_standstill[i] - r.q_cut[i]));
      std::snprintf(drift, sizeof drift, "%.1e", r.drift[i]);
    }
    std::printf("| %d | %+.4f | %.3e | %s | %s | %.3e | %s | %.1e |\n", i + 1, v,
                v * v / (2.0 * m.qdd_max[i]), dist, from_cut, m15[i], drift, r.qd_end[i]);
  }
}

nlohmann::json ToJson(const std::string& scheme, const KillStopResult& r, const lvi::model::Model& m) {
  nlohmann::json j;
  j["scheme"] = scheme;
  j["cut_time_s"] = static_cast<double>(r.cut_step) * r.dt;
  j["peak_joint"] = r.peak_joint + 1;
  j["qd_cut"] = Vec(r.qd_cut);
  j["trip_after_last_command_ms"] = static_cast<double>(r.trip_step - r.cut_step + 1) * r.dt * 1e3;
  j["qd_trip"] = Vec(r.qd_engage);
  Eigen::VectorXd bound(r.n);
  for (int i = 0; i < r.n; ++i) bound[i] = r.qd_engage[i] * r.qd_engage[i] / (2.0 * m.qdd_max[i]);
  j["distance_bound_rad"] = Vec(bound);
  j["standstill"] = r.standstill_step >= 0;
  if (r.standstill_step >= 0) {
    j["standstill_after_trip_ms"] = static_cast<double>(r.standstill_step - r.trip_step) * r.dt * 1e3;
    j["stop_distance_rad"] = Vec(r.stop_distance);
    j["drift_rad"] = Vec(r.drift);
    j["drift_max_rad"] = r.drift.maxCoeff();
  }
  j["settled_after_trip_ms"] =
      r.settled_step >= 0 ? static_cast<double>(r.settled_step - r.trip_step) * r.dt * 1e3 : -1.0;
  j["braking_ms"] = static_cast<double>(r.braking_steps) * r.dt * 1e3;
  j["max_excursion_rad"] = Vec(r.max_excursion);
  j["motion_at_1_5s_rad"] = Vec(MotionAt(r, 1.5));
  j["qd_end"] = Vec(r.qd_end);
  j["max_tau_ratio"] = r.max_tau_ratio;
  j["max_qdd_ratio"] = r.max_qdd_ratio;
  j["nonfinite_steps"] = r.nonfinite;
  j["standstill_lost_steps"] = r.standstill_lost_steps;
  j["clamped_steps"] = r.clamped_steps;
  return j;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  return v[i];
}

// Wall time per call of SafeStop::Step (braking from 0.9 qd_max, then holding) and, in the same
// run interleaved call by call, of the previous hold law (ComputeGravity, g - 10 qd, clamp), and
// of BulletPlant::Step for scale. Per run: median and p99 over `steps` calls; printed: every
// run's figures and the median over runs, plus the ratio stop / previous law per run.
void Timing(const lvi::model::Model& m, int runs, int steps) {
  using Clock = std::chrono::steady_clock;
  Eigen::VectorXd q(6), qd0(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  for (int i = 0; i < 6; ++i) qd0[i] = (i % 2 == 0 ? 0.9 : -0.9) * m.qd_max[i];
  std::vector<double> med_stop, p99_stop, med_old, p99_old, med_plant, ratio;
  for (int run = 0; run < runs; ++run) {
    lvi::plant::BulletPlant plant(m);
    plant.Reset(q, qd0);
    lvi::plant::SafeStop stop(m, plant.settings().dt);
    lvi::model::Data data(m);
    Eigen::VectorXd old = Eigen::VectorXd::Zero(6);
    std::vector<double> ts, to, tp;
    ts.reserve(static_cast<size_t>(steps));
    to.reserve(static_cast<size_t>(steps));
    tp.reserve(static_cast<size_t>(steps));
    for (int k = 0; k < steps; ++k) {
      const auto a = Clock::now();
      stop.Step(lvi::plant::Mode::kSafe, plant.q(), plant.qd());
      const auto b = Clock::now();
      lvi::model::ComputeGravity(m, data, plant.q());
      old.noalias() = data.g - 10.0 * plant.qd();
      for (int i = 0; i < 6; ++i) old[i] = std::clamp(old[i], -m.tau_max[i], m.tau_max[i]);
      const auto c = Clock::now();
      plant.Step(stop.tau());
      const auto d = Clock::now();
      ts.push_back(std::chrono::duration<double, std::micro>(b - a).count());
      to.push_back(std::chrono::duration<double, std::micro>(c - b).count());
      tp.push_back(std::chrono::duration<double, std::micro>(d - c).count());
    }
    med_stop.push_back(Percentile(ts, 0.5));
    p99_stop.push_back(Percentile(ts, 0.99));
    med_old.push_back(Percentile(to, 0.5));
    p99_old.push_back(Percentile(to, 0.99));
    med_plant.push_back(Percentile(tp, 0.5));
    ratio.push_back(med_stop.back() / med_old.back());
    std::printf("run %d: SafeStop::Step median %.2f us p99 %.2f us | previous law median %.2f us p99 %.2f us | "
                "ratio %.2f | BulletPlant::Step median %.2f us\n",
                run + 1, med_stop.back(), p99_stop.back(), med_old.back(), p99_old.back(), ratio.back(),
                med_plant.back());
  }
  std::printf("median over %d runs: SafeStop::Step median %.2f us, p99 %.2f us; previous law %.2f us; "
              "ratio %.2f; BulletPlant::Step %.2f us\n",
              runs, Percentile(med_stop, 0.5), Percentile(p99_stop, 0.5), Percentile(med_old, 0.5),
              Percentile(ratio, 0.5), Percentile(med_plant, 0.5));
}

// The plant with friction on, driven by tau = g(q) exactly (no stop law) and by SafeStop, from
// rest at a pose except joint 3 at 0.01 rad/s: max |qd_i| over the last of 3 s. With a friction
// model that let the arm settle this would be ~0.
void FrictionCheck(const lvi::model::Model& m) {
  Eigen::VectorXd q(6), qd0 = Eigen::VectorXd::Zero(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  qd0[2] = 0.01;
  lvi::plant::PlantSettings ps;
  ps.friction = true;
  for (int law = 0; law < 2; ++law) {
    lvi::plant::BulletPlant plant(m, ps);
    plant.Reset(q, qd0);
    lvi::model::Data data(m);
    lvi::plant::SafeStop stop(m, ps.dt);
    Eigen::VectorXd vmax = Eigen::VectorXd::Zero(6);
    for (int k = 0; k < 3000; ++k) {
      if (law == 0) {
        lvi::model::ComputeGravity(m, data, plant.q());
        plant.Step(data.g);
      } else {
        stop.Step(lvi::plant::Mode::kSafe, plant.q(), plant.qd());
        plant.Step(stop.tau());
      }
      if (k >= 2000) vmax = vmax.cwiseMax(plant.qd().cwiseAbs());
    }
    std::printf("friction on, %s: max |qd_i| over t in [2, 3] s:", law == 0 ? "tau = g(q)" : "SafeStop");
    for (int i = 0; i < 6; ++i) std::printf(" %.2e", vmax[i]);
    std::printf(" rad/s\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path = std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml";
  std::string scheme, law = "stop";
  bool all = false, sync = false, json = false;
  double cut_time = -1.0;
  bool timing = false, friction = false;
  int runs = 5, steps = 20000;
  CLI::App app{"Safe stop after a controller kill at the highest joint speed, in process"};
  app.add_option("--scenario", scenario_path, "scenario file")->capture_default_str();
  app.add_option("--scheme", scheme, "scheme (default: the scenario's)");
  app.add_flag("--all-schemes", all, "mtn iwt man mke mvn");
  app.add_option("--law", law, "hold law: stop (SafeStop) or damping (the previous g - 10 qd)")
      ->check(CLI::IsMember({"stop", "damping"}));
  app.add_flag("--synchronized", sync, "SafeStop: all joints stop together");
  app.add_option("--cut-time", cut_time, "kill at this plant time (s) instead of at the highest speed");
  app.add_flag("--json", json, "one JSON line per scheme instead of tables");
  app.add_flag("--timing", timing, "time SafeStop::Step per call instead (median, p99 per run)");
  app.add_flag("--friction-check", friction, "the plant's friction chatter under tau = g(q) and SafeStop");
  app.add_option("--runs", runs, "--timing: runs")->check(CLI::Range(1, 1000));
  app.add_option("--steps", steps, "--timing: calls per run")->check(CLI::Range(1, 10000000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "safe_stop_bench: " << e.what() << "\n";
    return 2;
  }
  try {
    const lvi::control::Scenario sc = lvi::control::LoadScenarioFile(scenario_path);
    const lvi::model::Model m = lvi::model::LoadUrdfFile(sc.urdf);
    if (friction) {
      FrictionCheck(m);
      return 0;
    }
    if (timing) {
      Timing(m, runs, steps);
      return 0;
    }
    std::vector<std::string> schemes;
    if (all) schemes = {"mtn", "iwt", "man", "mke", "mvn"};
    else schemes = {scheme.empty() ? sc.scheme : scheme};
    for (const std::string& s : schemes) {
      KillStopSettings ks;
      ks.scheme = s;
      ks.cut_time = cut_time;
      ks.law = law == "stop" ? HoldLaw::kSafeStop : HoldLaw::kDamping;
      ks.stop.synchronized = sync;
      if (ks.law == HoldLaw::kDamping) ks.max_stop_time = 11.5;  // it never reaches the band
      const KillStopResult r = lvi::plant::testing::RunKillStop(sc, ks);
      if (json) std::cout << ToJson(s, r, m).dump() << "\n";
      else PrintTable(s, r, m);
    }
  } catch (const std::exception& e) {
    std::cerr << "safe_stop_bench: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
