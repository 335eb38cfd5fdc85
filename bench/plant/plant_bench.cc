// Plant benchmarks, one JSON object on stdout:
//  - step: wall time of BulletPlant::Step() per call (median, p99 over --steps calls, per run),
//    for the default plant (1 substep), 16 substeps, rotor inertia off, and a joint held at a
//    hard stop (the Bullet world's constraint solver path). The arm starts at a general pose
//    under gravity compensation, so it stays in the free regime unless stated.
//  - lockstep: closed loop through LCM memq:// with a gravity-compensation controller answering
//    each state inside the LCM callback (one thread); simulated seconds per wall second.
// Usage: plant_bench [--runs R] [--steps N] [--loop-steps M]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_loop.h"

namespace {

using lvi::model::Model;
using Clock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  return v[i];
}

Eigen::VectorXd Pose() {
  Eigen::VectorXd q(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  return q;
}

nlohmann::json StepBench(const Model& m, const lvi::plant::PlantSettings& s, bool at_stop,
                         int runs, int steps) {
  nlohmann::json out;
  out["substeps"] = s.substeps;
  out["rotor_inertia"] = s.rotor_inertia;
  out["at_stop"] = at_stop;
  std::vector<double> medians, p99s;
  lvi::model::Data data(m);
  for (int r = 0; r < runs; ++r) {
    lvi::plant::BulletPlant dut(m, s);
    Eigen::VectorXd q = Pose();
    dut.Reset(q, Eigen::VectorXd::Zero(6));
    lvi::model::ComputeGravity(m, data, q);
    Eigen::VectorXd tau = data.g;
    if (at_stop) {
      tau[2] = m.tau_max[2];
      for (int k = 0; k < 2000; ++k) dut.Step(tau);  // drive joint 3 into its stop
    }
    std::vector<double> t(static_cast<size_t>(steps));
    for (int k = 0; k < steps; ++k) {
      const auto t0 = Clock::now();
      dut.Step(tau);
      t[static_cast<size_t>(k)] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    }
    if (at_stop && !dut.at_limit()) std::cerr << "plant_bench: joint not at its stop\n";
    medians.push_back(Percentile(t, 0.5));
    p99s.push_back(Percentile(t, 0.99));
  }
  out["median_us_per_run"] = medians;
  out["p99_us_per_run"] = p99s;
  out["median_us"] = Percentile(medians, 0.5);
  out["p99_us"] = Percentile(p99s, 0.5);
  return out;
}

struct GravityController {
  GravityController(lcm::LCM& lcm, const Model& m) : lcm_(lcm), model_(m), data_(m) {
    lcm_.subscribe(lvi::kStateChannel, &GravityController::OnState, this);
    cmd_.tau.resize(static_cast<size_t>(m.nq));
  }
  void OnState(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* s) {
    Eigen::Map<const Eigen::VectorXd> q(s->q.data(), s->num_joints);
    lvi::model::ComputeGravity(model_, data_, q);
    cmd_.utime = s->utime;
    cmd_.seq = seq_++;
    cmd_.state_seq = s->seq;
    cmd_.session_id = 11;
    cmd_.publish_wall_utime = 0;
    cmd_.num_joints = s->num_joints;
    for (int i = 0; i < s->num_joints; ++i) cmd_.tau[static_cast<size_t>(i)] = data_.g[i];
    lcm_.publish(lvi::kCommandChannel, &cmd_);
  }
  lcm::LCM& lcm_;
  const Model& model_;
  lvi::model::Data data_;
  lvi::joint_command_t cmd_;
  int64_t seq_ = 0;
};

nlohmann::json LockstepBench(const Model& m, int runs, int steps) {
  nlohmann::json out;
  std::vector<double> factors, rates;
  for (int r = 0; r < runs; ++r) {
    lcm::LCM lcm("memq://");
    lvi::plant::BulletPlant dut(m);
    dut.Reset(Pose(), Eigen::VectorXd::Zero(6));
    lvi::plant::CommandFilter filter(6);
    GravityController ctl(lcm, m);
    lvi::plant::LoopSettings s;
    s.max_steps = steps;
    s.republish_timeout = 1.0;
    std::atomic<bool> stop{false};
    const lvi::plant::LoopCounters c = lvi::plant::RunPlantLoop(lcm, dut, m, filter, s, stop);
    factors.push_back(c.sim_seconds / c.wall_seconds);
    rates.push_back(static_cast<double>(c.steps) / c.wall_seconds);
    if (c.republished != 0 || c.filter.rejected != 0) {
      std::cerr << "plant_bench: lockstep run " << r << " republished " << c.republished
                << " rejected " << c.filter.rejected << "\n";
    }
  }
  out["steps_per_run"] = steps;
  out["realtime_factor_per_run"] = factors;
  out["steps_per_second_per_run"] = rates;
  out["realtime_factor_median"] = Percentile(factors, 0.5);
  out["realtime_factor_min"] = *std::min_element(factors.begin(), factors.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5, steps = 20000, loop_steps = 20000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (v <= 0) {
      std::cerr << "plant_bench: " << a << ": expected a positive integer, got " << argv[i + 1] << "\n";
      return 2;
    }
    if (a == "--runs") runs = v;
    else if (a == "--steps") steps = v;
    else if (a == "--loop-steps") loop_steps = v;
    else {
      std::cerr << "plant_bench: unknown option " << a << " (expected --runs, --steps, --loop-steps)\n";
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::cerr << "plant_bench: usage: plant_bench [--runs R] [--steps N] [--loop-steps M]\n";
    return 2;
  }
  try {
    const Model m = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
    nlohmann::json j;
    lvi::plant::PlantSettings def;
    j["step_default"] = StepBench(m, def, false, runs, steps);
    lvi::plant::PlantSettings s16;
    s16.substeps = 16;
    j["step_16_substeps"] = StepBench(m, s16, false, runs, std::max(1, steps / 8));
    lvi::plant::PlantSettings norotor;
    norotor.rotor_inertia = false;
    j["step_no_rotor_inertia"] = StepBench(m, norotor, false, runs, steps);
    j["step_at_hard_stop"] = StepBench(m, def, true, runs, steps);
    j["lockstep_memq"] = LockstepBench(m, runs, loop_steps);
    std::cout << j.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "plant_bench: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
