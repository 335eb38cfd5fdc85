#pragma once
// Test helpers: read LCM event logs, blank the wall-clock fields, replay states into a fresh
// controller core.
//
// Wall-clock fields (the only ones two lockstep runs may differ in):
//   joint_state_t.publish_wall_utime, joint_command_t.publish_wall_utime  CLOCK_REALTIME stamps
//   control_status_t.solve_us, control_status_t.tick_us                   measured durations
//   the event log's own event timestamps                                  LCM receive time
// Everything else (every q, qd, tau, x, qdd, seq, utime, flags, status string, iteration count,
// KKT residual, EE error, ...) must be bit-identical.

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "controller/control/controller.h"
#include "controller/lcm/controller_lcm.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"

namespace lvi::testing {

struct Event {
  int64_t eventnum = 0;
  int64_t timestamp = 0;
  std::string channel;
  std::vector<uint8_t> data;
};

inline std::vector<Event> ReadLog(const std::string& path) {
  std::vector<Event> out;
  lcm::LogFile log(path, "r");
  if (!log.good()) return out;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    Event ev;
    ev.eventnum = e->eventnum;
    ev.timestamp = e->timestamp;
    ev.channel = e->channel;
    const auto* p = static_cast<const uint8_t*>(e->data);
    ev.data.assign(p, p + e->datalen);
    out.push_back(std::move(ev));
  }
  return out;
}

inline std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

template <typename Msg>
bool Decode(const Event& e, Msg& m) {
  return m.decode(e.data.data(), 0, static_cast<int>(e.data.size())) == static_cast<int>(e.data.size());
}

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

// The event's bytes with the wall-clock fields set to 0 (unknown channels unchanged;
// undecodable data returned as is, so a comparison still sees it).
inline std::vector<uint8_t> WithoutWallClock(const Event& e) {  // and the loop timing stamps
  if (e.channel == lvi::kStateChannel) {
    lvi::joint_state_t m{};
    if (!Decode(e, m)) return e.data;
    m.publish_wall_utime = 0;
    // The loop timing block (CLOCK_MONOTONIC stamps, and the seq they are for).
    m.step_done_mono_ns = m.publish_mono_ns = m.prev_sent_mono_ns = 0;
    m.timed_command_seq = 0;
    m.command_receive_mono_ns = m.command_apply_mono_ns = 0;
    return Encode(m);
  }
  if (e.channel == lvi::kCommandChannel) {
    lvi::joint_command_t m{};
    if (!Decode(e, m)) return e.data;
    m.publish_wall_utime = 0;
    return Encode(m);
  }
  if (e.channel == lvi::kStatusChannel) {
    lvi::control_status_t m{};
    if (!Decode(e, m)) return e.data;
    m.solve_us = 0.0;
    m.tick_us = 0.0;
    m.state_step_done_mono_ns = m.state_publish_mono_ns = m.state_arrival_mono_ns = 0;
    m.state_decoded_mono_ns = m.tick_start_mono_ns = m.step_done_mono_ns = 0;
    m.command_signed_mono_ns = m.command_sent_mono_ns = 0;
    return Encode(m);
  }
  return e.data;
}

// Bitwise equality of doubles (distinguishes -0.0 from 0.0 and compares NaN payloads).
inline bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

struct ReplayResult {
  int64_t states = 0;            // state events fed to the controller (accepted)
  int64_t commands_compared = 0;
  int64_t tau_mismatches = 0;    // commands whose tau differs bitwise from the logged one
  int64_t status_mismatches = 0; // statuses whose x, qdd or ee_error differ bitwise
  int64_t first_mismatch_seq = -1;
  int64_t unanswered_commands = 0;  // logged commands without a replayed one
};

// Feeds every state event of `events` (in log order) into `ctl` through the controller's
// StateDecoder, as the controller loop does, and compares each replayed command with the
// logged command (and status) that answers the same state. `mutate` may change a state
// before it is replayed (negative controls).
template <typename Mutate>
ReplayResult Replay(const std::vector<Event>& events, control::Controller& ctl, Mutate mutate) {
  ReplayResult r;
  control::StateDecoder decoder(ctl.num_joints());
  control::JointState js;
  control::StateMeta meta;
  bool have = false;
  lvi::joint_command_t replayed_cmd, logged_cmd;
  lvi::control_status_t replayed_status, logged_status;
  int64_t seq = 0;
  for (const Event& e : events) {
    if (e.channel == lvi::kStateChannel) {
      lvi::joint_state_t s{};
      if (!Decode(e, s)) continue;
      mutate(s);
      if (decoder.Decode(s, js, meta) != control::StateCheck::kAccepted) continue;
      ++r.states;
      const control::Command& c = ctl.Step(js, js.t);
      control::CommandEnvelope env;
      env.seq = seq++;
      control::ToLcm(c, env, replayed_cmd);
      control::ToLcm(c, env, replayed_status);
      have = true;
    } else if (e.channel == lvi::kCommandChannel) {
      if (!Decode(e, logged_cmd)) continue;
      if ((logged_cmd.flags & lvi::joint_command_t::FLAG_HELLO) != 0) continue;  // an announcement
      if (!have || logged_cmd.state_seq != replayed_cmd.state_seq) {
        ++r.unanswered_commands;
        continue;
      }
      ++r.commands_compared;
      if (!SameBits(logged_cmd.tau, replayed_cmd.tau)) {
        ++r.tau_mismatches;
        if (r.first_mismatch_seq < 0) r.first_mismatch_seq = logged_cmd.state_seq;
      }
    } else if (e.channel == lvi::kStatusChannel) {
      if (!Decode(e, logged_status) || !have || logged_status.state_seq != replayed_status.state_seq) {
        continue;
      }
      const bool same = SameBits(logged_status.x, replayed_status.x) &&
                        SameBits(logged_status.qdd, replayed_status.qdd) &&
                        std::memcmp(&logged_status.ee_error, &replayed_status.ee_error, sizeof(double)) == 0 &&
                        logged_status.iterations == replayed_status.iterations &&
                        logged_status.solver_status == replayed_status.solver_status;
      if (!same) ++r.status_mismatches;
    }
  }
  return r;
}

inline ReplayResult Replay(const std::vector<Event>& events, control::Controller& ctl) {
  return Replay(events, ctl, [](lvi::joint_state_t&) {});
}

}  // namespace lvi::testing
