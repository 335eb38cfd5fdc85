// lvi_fault: fault injection and fault analysis for lvictl's LCM processes.
//
//   lvi_fault relay --pair FROM:TO [--pair ...] --drop P [--seed S]
//       Forwards every message of channel FROM to channel TO unchanged, except that each one is
//       dropped with probability P (seeded, reproducible for the same message order). Runs
//       until SIGINT/SIGTERM or --duration; prints {"relay": {FROM: {received, forwarded,
//       dropped}}} on stdout.
//   lvi_fault impostor [--session ID] [--tau T] [--rate HZ] [--duration S]
//       A second controller: publishes well-formed commands (tau = T on every joint) of its own
//       session on the command channel. Prints {"impostor": {sent, session_id}}.
//   lvi_fault bad-commands [--session ID] [--repeat R]
//       Acts as the controller of a plant running alone in real time (answers every state with
//       the torque the plant applied: a hold) and slips hand-written bad commands between the
//       good ones: wrong joint count, NaN, Inf, session 0, a foreign session, duplicate and
//       stale seq, truncated bytes, wrong fingerprint, lying length fields (1e6 and -1 joints),
//       garbage, and huge torques. Prints what it sent per kind and the last state it saw.
//   lvi_fault bad-states [--repeat R]
//       Publishes bad states on the state channel next to a running plant: wrong joint count,
//       NaN, Inf, duplicate, out-of-order and negative seq, truncated, wrong fingerprint, and
//       length fields that lie (1e6 joints, -1 joints).
//   lvi_fault snapshot
//       Waits for one state and prints its q as a comma-separated list.
//   lvi_fault resume-scenario --scenario FILE --q LIST --out FILE
//       Writes a scenario that finishes FILE's line from the measured configuration LIST, the
//       plan of lvi_controller --resume (control::PlanResume, controller/control/resume.h):
//       q0 = LIST, line.start = "fk", line.delta = end - fk(LIST), duration scaled by the
//       remaining length (at least 1 s). Prints {"q", "start", "end", "remaining_m",
//       "original_length_m", "duration"}.
//   lvi_fault hostile [--capture S] [--duration S] [--rate HZ] [--seed S] [--flood]
//       A publisher without the key (sim/hostile.h): captures genuine traffic, then sends
//       garbage, truncated, bit-flipped and forged copies, wrong joint counts, NaN, other
//       sessions, unsigned commands, and byte-exact replays of genuine states, commands and
//       statuses. Prints {"hostile": {"sent": {kind: n}, ...}}.
//   lvi_fault wire-attack --attack fragments,big,junk,names [--channel CH] [--to ADDR] ...
//       Raw LCM datagrams without the key (tools/fault/wire_attack.cc): LC03 fragment pairs of a
//       message claiming 200 MB, 65 KB and small junk, many distinct channel names, to the group
//       or as unicast to --to ADDR. Prints {"wire_attack": {"sent": {kind: n}, ...}}.
//   lvi_fault replay --log FILE [--channel CH] [--seq-min A] [--seq-max B] [--copies-per-ms R]
//                    [--duration S] [--pace] [--unique]
//       A recorder without the key: republishes recorded messages of CH (default the state
//       channel) from an event log byte for byte, with their original MAC, R copies per ms (or
//       once each at the recorded pace). Prints {"replay": {"loaded", "sent", ...}}.
//   lvi_fault analyze --log FILE [--urdf FILE]
//       Reads an event log written by lvi_logger and prints fault figures as JSON (sessions
//       with their first/last reference and first measured EE position from the statuses,
//       watchdog transitions, takeover torque jumps, limit margins, plant-silence reaction).
//
// One file per subcommand (tools/fault/<name>.cc), what they share in fault_common.h; this file
// only dispatches.
//
// Every subcommand takes --lcm-url and the three --*-channel flags where it uses them, and
// --key-file: with it, what lvi_fault publishes is signed and what it reads is verified (the
// relay re-signs what it forwards for the new channel); without it nothing is signed and
// nothing verified. Bad usage or any error: one line on stderr, exit status 2
// (lvi::cli::RunMain, common/cli/run_main.h).
#include <vector>

#include <CLI/CLI.hpp>

#include "common/cli/run_main.h"
#include "tools/fault/fault_common.h"

int main(int argc, char** argv) {
  using namespace lvi::tools::fault;
  CLI::App app{"lvi_fault: fault injection (relay with drops, impostor controller, bad commands and "
               "states) and fault analysis of lvictl event logs",
               "lvi_fault"};
  app.require_subcommand(1);
  CommonOptions common;
  const std::vector<Subcommand> subs = {
      AddRelay(app, common),          AddImpostor(app, common), AddBadCommands(app, common),
      AddBadStates(app, common),      AddSnapshot(app, common), AddResumeScenario(app, common),
      AddHostile(app, common),        AddAnalyze(app, common),  AddWireAttack(app, common),
      AddReplay(app, common)};
  return lvi::cli::RunMain(app, argc, argv, [&] {
    SetKeyFile(common.key_file);
    InstallSignals();
    for (const Subcommand& s : subs) {
      if (*s.app) return s.run();
    }
    return lvi::cli::kExitUsage;
  });
}
