// lvi_fault hostile [--capture S] [--duration S] [--rate HZ] [--seed S] [--flood]
//   A publisher without the key (sim/hostile.h): captures genuine traffic, then sends garbage,
//   truncated, bit-flipped and forged copies, wrong joint counts, NaN, other sessions, unsigned
//   commands, and byte-exact replays of genuine states, commands and statuses. Prints
//   {"hostile": {"sent": {kind: n}, ...}}.
#include <memory>

#include "sim/hostile.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {

Subcommand AddHostile(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<HostileOptions>();
  CLI::App* s = app.add_subcommand(
      "hostile", "publish hostile traffic without the key: garbage, forgeries, replays (see hostile.h)");
  AddCommonOptions(s, c, true);
  s->add_option("--capture", o->capture_s, "s of genuine traffic to capture first")->capture_default_str();
  s->add_option("--duration", o->duration_s, "s of hostile traffic")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--rate", o->rate_hz, "messages per second")->capture_default_str();
  s->add_option("--seed", o->seed, "random seed")->capture_default_str();
  s->add_flag("--flood", o->flood_only, "only random command-sized bytes (load measurement)");
  return {s, [&c, o] {
            HostileOptions h = *o;
            h.lcm_url = c.url;
            h.state_channel = c.state_ch;
            h.command_channel = c.cmd_ch;
            h.status_channel = c.status_ch;
            return RunHostile(h);
          }};
}

}  // namespace lvi::tools::fault
