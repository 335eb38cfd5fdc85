// lvi_fault replay --log FILE [--channel CH] [--seq-min A] [--seq-max B] [--copies-per-ms R]
//                  [--duration S] [--pace] [--unique]
//   A recorder without the key: reads the messages of channel CH (default: the state channel)
//   from an LCM event log (lvi_logger's events.lcmlog, which holds the bytes as they came off the
//   bus, MAC included), keeps those whose seq field (bytes 16..23: joint_state_t.seq and
//   joint_command_t.seq) is in [A, B], and republishes them on CH byte for byte, unchanged and
//   unsigned by lvi_fault: they carry their original, valid MAC.
//   Default: R copies every millisecond (cycling through the kept messages) for S seconds.
//   --pace: each kept message once, at its original spacing (the log's timestamps), from the
//   first; then stops (a recorded run replayed as it happened; --duration still bounds it).
//   --unique: keep only the first recorded copy of each seq (a log that itself holds replays).
//   Reading stops at the first incomplete event, so a log still being written can be used.
//   Prints {"replay": {"loaded": n, "sent": m, "seq_first": .., "seq_last": ..}}.
#include <cstring>
#include <iostream>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/clock/clock.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct ReplayOptions {
  std::string log, channel;
  int64_t seq_min = 0, seq_max = INT64_MAX;
  int copies_per_ms = 1;
  double duration = 5.0;
  bool pace = false;
  bool unique = false;
};

struct Recorded {
  std::vector<uint8_t> bytes;
  int64_t timestamp_us = 0;  // the log's receive time
  int64_t seq = 0;
};

constexpr int kSeqOffset = 8 + 8;  // fingerprint, utime

int64_t SeqOf(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[kSeqOffset + i];
  return static_cast<int64_t>(v);
}

std::vector<Recorded> Load(const ReplayOptions& o) {
  lcm::LogFile log(o.log, "r");
  if (!log.good()) throw std::runtime_error("cannot open event log '" + o.log + "'");
  std::vector<Recorded> out;
  std::set<int64_t> seen;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel != o.channel || ev->datalen < kSeqOffset + 8) continue;
    const auto* d = static_cast<const uint8_t*>(ev->data);
    const int64_t seq = SeqOf(d);
    if (seq < o.seq_min || seq > o.seq_max) continue;
    if (o.unique && !seen.insert(seq).second) continue;
    out.push_back({std::vector<uint8_t>(d, d + ev->datalen), ev->timestamp, seq});
  }
  if (out.empty()) {
    throw std::runtime_error("event log '" + o.log + "' has no message on " + o.channel + " with seq in [" +
                             std::to_string(o.seq_min) + ", " + std::to_string(o.seq_max) + "]");
  }
  return out;
}

int RunReplay(const CommonOptions& c, ReplayOptions o) {
  if (o.channel.empty()) o.channel = c.state_ch;
  const std::vector<Recorded> kept = Load(o);
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  auto send = [&](const Recorded& r) {
    return lcm.publish(o.channel, r.bytes.data(), static_cast<unsigned int>(r.bytes.size())) == 0;
  };
  int64_t sent = 0, errors = 0;
  const double start = NowS();
  if (o.pace) {
    for (const Recorded& r : kept) {
      if (Stopped() || NowS() - start >= o.duration) break;
      const double due = start + 1e-6 * static_cast<double>(r.timestamp_us - kept.front().timestamp_us);
      clock::SleepUntilNs(static_cast<int64_t>(due * 1e9), Stopped);
      send(r) ? ++sent : ++errors;
    }
  } else {
    double next = start;
    std::size_t i = 0;
    while (!Stopped() && NowS() - start < o.duration) {
      for (int k = 0; k < o.copies_per_ms; ++k) {
        send(kept[i]) ? ++sent : ++errors;
        i = (i + 1) % kept.size();
      }
      next += 1e-3;
      clock::SleepUntilNs(static_cast<int64_t>(next * 1e9), Stopped);
    }
  }
  std::cout << nlohmann::json{{"replay", {{"loaded", kept.size()}, {"sent", sent}, {"publish_errors", errors},
                                          {"channel", o.channel}, {"seq_first", kept.front().seq},
                                          {"seq_last", kept.back().seq}}}}.dump()
            << std::endl;
  return 0;
}

}  // namespace

Subcommand AddReplay(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* s = app.add_subcommand("replay", "republish recorded messages from an event log, byte for byte");
  AddCommonOptions(s, c, true);
  s->add_option("--log", o->log, "event log (lvi_logger's events.lcmlog)")->required();
  s->add_option("--channel", o->channel, "channel to replay (default: the state channel)");
  s->add_option("--seq-min", o->seq_min, "keep messages with seq >= this")->capture_default_str();
  s->add_option("--seq-max", o->seq_max, "keep messages with seq <= this");
  s->add_option("--copies-per-ms", o->copies_per_ms, "copies sent every millisecond")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  s->add_option("--duration", o->duration, "s")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_flag("--pace", o->pace, "each kept message once at its recorded spacing, then stop");
  s->add_flag("--unique", o->unique, "keep only the first recorded copy of each seq");
  return {s, [&c, o] { return RunReplay(c, *o); }};
}

}  // namespace lvi::tools::fault
