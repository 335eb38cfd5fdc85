// lvi_plant: the Bullet plant of the URDF's arm (PUMA560 by default) as a process. Publishes the joint state after every step
// and takes torque commands, in lockstep or real time (plant/plant_loop.h). Any error in the
// configuration or at start-up: one line on stderr, exit status 2. SIGINT/SIGTERM: stops
// cleanly and prints its counters as one JSON line on stdout.
#include <atomic>
#include <csignal>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <sodium.h>

#include "common/cli/signals.h"
#include "common/transport/udpm_bus.h"
#include "common/cli/run_main.h"
#include "common/loop/cpu_latency.h"
#include "common/loop/memory_lock.h"
#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_config.h"
#include "plant/plant_loop.h"

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int /*sig*/) { g_stop.store(true); }

// The plant's configuration and state at start; throws on anything bad (one line by Guard).
int Run(int argc, char** argv) {
  using namespace lvi;
  plant::PlantConfig cfg;
  if (!plant::ParseCommandLine(argc, argv, cfg)) return 0;
  cfg.loop.auth = wire::Authenticator::FromOptions(cfg.key_file, cfg.insecure);
  // This run's id: commands recorded in any other run of the plant are void (kWrongPlant).
  int64_t plant_session = 0;
  while (plant_session == 0) {
    randombytes_buf(&plant_session, sizeof plant_session);
    plant_session &= INT64_MAX;  // positive, as the controller's session ids
  }
  cfg.filter.plant_session_id = plant_session;
  const model::Model model = model::LoadUrdfFile(plant::UrdfPath(cfg));
  plant::BulletPlant dut(model, cfg.plant);
  Eigen::VectorXd q0 = cfg.q0, qd0 = cfg.qd0;
  // No --q0 and no [start] q: q = 0 clamped into each joint's limits, for any arm (launch.sh
  // passes the scenario's q0; config/plant.toml holds the paper task's start for the PUMA560).
  if (q0.size() == 0) q0 = Eigen::VectorXd::Zero(model.nq).cwiseMax(model.q_min).cwiseMin(model.q_max);
  if (qd0.size() == 0) qd0 = Eigen::VectorXd::Zero(model.nq);
  dut.Reset(q0, qd0);
  plant::CommandFilter filter(model.nq, cfg.filter);
  // udpm:// on the own socket (common/transport/udpm_bus.h) unless --transport lcm; the LCM
  // library for memq:// and every other URL.
  const bool udpm = cfg.transport == "udpm" || (cfg.transport == "auto" && transport::IsUdpmUrl(cfg.lcm_url));
  if (!udpm && transport::IsSplitUrl(cfg.lcm_url)) throw std::runtime_error(transport::SplitNeedsUdpm(cfg.lcm_url));
  std::unique_ptr<transport::UdpmBus> bus;
  std::unique_ptr<lcm::LCM> lcm;
  if (udpm) {
    // A command is ~140 bytes: a few KB of buffer, longer datagrams are truncated and dropped.
    // split=1 in the URL: the commands on PORT+1, the only port this bus then reads.
    bus = std::make_unique<transport::UdpmBus>(cfg.lcm_url, std::vector<std::string>{cfg.loop.command_channel},
                                               false, 4096, transport::UdpmBus::kControlRecvBufBytes,
                                               cfg.loop.command_channel);
  } else {
    lcm = std::make_unique<lcm::LCM>(cfg.lcm_url);
    if (!lcm->good()) throw std::runtime_error("cannot open LCM with URL \"" + cfg.lcm_url + "\"");
  }
  // Warned only once every input is valid, so that a bad file still gives one line.
  if (!cfg.loop.auth.secure()) std::cerr << wire::InsecureWarning("lvi_plant") << std::endl;
  // --mlockall last, once everything is built: the pages the loop uses are resident, its
  // stack prefaulted, and what is mapped later is locked when mapped.
  bool locked = false;
  if (cfg.lock_memory) {
    locked = loop::LockMemory();
    if (!locked) {
      std::cerr << "lvi_plant: warning: mlockall failed (" << std::strerror(errno)
                << "); running with pageable memory" << std::endl;
    }
  }
  std::optional<loop::CpuLatencyRequest> cpu_latency;  // held until Run returns
  if (cfg.cpu_latency_us >= 0) {
    cpu_latency.emplace(cfg.cpu_latency_us);
    if (!cpu_latency->held()) std::cerr << cpu_latency->RefusedWarning("lvi_plant") << std::endl;
  }
  lvi::cli::InstallStopSignals(OnSignal);
  plant::LoopCounters c = bus ? plant::RunPlantLoop(*bus, dut, model, filter, cfg.loop, g_stop)
                              : plant::RunPlantLoop(*lcm, dut, model, filter, cfg.loop, g_stop);
  c.memory_locked = locked;
  c.cpu_latency_request_us = cpu_latency ? cpu_latency->us() : -1;
  std::cout << plant::CountersJson(c, cfg.loop.mode) << std::endl;
  return 0;
}

}  // namespace

// plant::ParseCommandLine (plant/plant_config.h) parses and prints --help itself; everything that
// escapes, its errors included, is mapped by lvi::cli::Guard (common/cli/run_main.h).
int main(int argc, char** argv) {
  return lvi::cli::Guard("lvi_plant", [&] { return Run(argc, argv); });
}
