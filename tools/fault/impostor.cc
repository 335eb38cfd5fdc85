// lvi_fault impostor [--session ID] [--plant-session ID] [--tau T] [--rate HZ] [--duration S]
//                    [--num-joints N]
//   A second controller: publishes well-formed commands (tau = T on every joint) of its own
//   session on the command channel, for plant run --plant-session (0: none; a forger that read
//   the run id off the states, which are not secret, gives it so that only the MAC stops it). Prints {"impostor": {sent, session_id, tau}}.
#include <iostream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/clock/clock.h"
#include "lvi/joint_command_t.hpp"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct ImpostorOptions {
  int64_t session = 0x5eedbad;
  int64_t plant_session = 0;
  double tau = 50.0, rate = 1000.0, duration = 2.0;
  int n = 6;
};

int RunImpostor(const CommonOptions& c, const ImpostorOptions& o) {
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  if (o.rate <= 0 || o.rate > 10000) throw std::runtime_error("--rate: expected (0, 10000] Hz");
  lvi::joint_command_t cmd{};
  cmd.session_id = o.session;
  cmd.plant_session_id = o.plant_session;
  cmd.num_joints = o.n;
  cmd.tau.assign(static_cast<std::size_t>(o.n), o.tau);
  int64_t sent = 0;
  const double period = 1.0 / o.rate;
  const double start = NowS();
  double next = start;
  while (!Stopped() && NowS() - start < o.duration) {
    cmd.seq = sent;
    cmd.state_seq = sent;
    cmd.utime = static_cast<int64_t>((NowS() - start) * 1e6);
    cmd.publish_wall_utime = WallUs();
    PublishMsg(lcm, c.cmd_ch, cmd);
    ++sent;
    next += period;
    clock::SleepUntilNs(static_cast<int64_t>(next * 1e9), Stopped);
  }
  std::cout << nlohmann::json{{"impostor", {{"sent", sent}, {"session_id", o.session}, {"tau", o.tau}}}}.dump()
            << std::endl;
  return 0;
}

}  // namespace

Subcommand AddImpostor(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<ImpostorOptions>();
  CLI::App* s = app.add_subcommand("impostor", "a second controller on the command channel");
  AddCommonOptions(s, c, true);
  s->add_option("--session", o->session, "session id")->capture_default_str();
  s->add_option("--plant-session", o->plant_session, "plant run id the commands carry (0: none)")
      ->capture_default_str();
  s->add_option("--tau", o->tau, "torque on every joint, N*m")->capture_default_str();
  s->add_option("--rate", o->rate, "Hz")->capture_default_str();
  s->add_option("--duration", o->duration, "s")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--num-joints", o->n, "joints")->check(CLI::Range(1, 64))->capture_default_str();
  return {s, [&c, o] { return RunImpostor(c, *o); }};
}

}  // namespace lvi::tools::fault
