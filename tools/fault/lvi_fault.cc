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
//   lvi_fault analyze --log FILE [--urdf FILE]
//       Reads an event log written by lvi_logger and prints fault figures as JSON (sessions
//       with their first/last reference and first measured EE position from the statuses,
//       watchdog transitions, takeover torque jumps, limit margins, plant-silence reaction).
//
// Every subcommand takes --lcm-url and the three --*-channel flags where it uses them, and
// --key-file: with it, what lvi_fault publishes is signed and what it reads is verified (the
// relay re-signs what it forwards for the new channel); without it nothing is signed and
// nothing verified. Bad usage or any error: one line on stderr, exit status 2.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "common/paths/paths.h"
#include "controller/control/controller.h"
#include "controller/control/resume.h"
#include "controller/control/scenario.h"
#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/wire_auth.h"
#include "sim/hostile.h"
#include "lvi/wire_check.h"
#include "lvi/wire_publish.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"

namespace lvi::tools {
namespace {

using json = nlohmann::json;

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

void InstallSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int64_t WallUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Handles LCM traffic for up to `seconds` (returns early on a signal).
// --key-file of every subcommand: what lvi_fault publishes is signed with it and what it reads
// is verified with it (lvi/wire_auth.h). Without a key nothing is signed (the MAC stays zero:
// a stranger's traffic, which every lvictl process with a key drops) and nothing is verified.
lvi::wire::Authenticator g_auth;

template <class Msg>
int PublishMsg(lcm::LCM& lcm, const std::string& channel, const Msg& msg) {
  std::vector<uint8_t> buf;
  return lvi::wire::PublishSigned(lcm, g_auth, channel, msg, buf);
}
// Raw bytes signed as they are (a key holder's own malformed message; it passes the MAC and
// must be stopped by the checks after it). Too short to carry a MAC: sent unchanged.
int PublishBytes(lcm::LCM& lcm, const std::string& channel, std::vector<uint8_t> bytes) {
  g_auth.Sign(channel, bytes.data(), static_cast<int>(bytes.size()));
  return lcm.publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
}

void HandleFor(lcm::LCM& lcm, double seconds) {
  const double end = NowS() + seconds;
  while (!g_stop.load()) {
    const double left = end - NowS();
    if (left <= 0) break;
    lcm.handleTimeout(static_cast<int>(std::max(1.0, std::min(left * 1000.0, 50.0))));
  }
}

std::vector<double> ParseList(const std::string& text, const std::string& flag) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x)) {
      throw std::runtime_error(flag + ": expected a comma-separated list of finite numbers, got \"" +
                               text + "\"");
    }
    v.push_back(x);
  }
  if (v.empty()) throw std::runtime_error(flag + ": expected at least one number");
  return v;
}

// ---------------------------------------------------------------- relay
struct RelayPair {
  std::string from, to;
  int64_t received = 0, forwarded = 0, dropped = 0, unverified = 0;
};

int RunRelay(const std::string& url, const std::vector<std::string>& pairs, double drop,
             uint64_t seed, double duration) {
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  std::vector<RelayPair> relays;
  for (const std::string& p : pairs) {
    const auto colon = p.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == p.size()) {
      throw std::runtime_error("--pair: expected FROM:TO, got \"" + p + "\"");
    }
    relays.push_back({p.substr(0, colon), p.substr(colon + 1)});
    if (relays.back().from == relays.back().to) {
      throw std::runtime_error("--pair: FROM and TO must differ, got \"" + p + "\"");
    }
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  struct Ctx {
    lcm::LCM* lcm;
    RelayPair* pair;
    std::mt19937_64* rng;
    std::uniform_real_distribution<double>* u;
    double drop;
  };
  std::vector<Ctx> ctx(relays.size());
  for (std::size_t i = 0; i < relays.size(); ++i) {
    ctx[i] = Ctx{&lcm, &relays[i], &rng, &u, drop};
    // Exact channel match: escape nothing (channel names here are plain identifiers).
    lcm::Subscription* s = lcm.subscribeFunction(
        relays[i].from,
        +[](const lcm::ReceiveBuffer* rbuf, const std::string&, Ctx* c) {
          ++c->pair->received;
          if ((*c->u)(*c->rng) < c->drop) {
            ++c->pair->dropped;
            return;
          }
          // The MAC binds the channel: with the key, a verified message is re-signed for the
          // channel it goes out on (a trusted relay); anything else is forwarded unchanged.
          const int len = static_cast<int>(rbuf->data_size);
          if (g_auth.secure() &&
              g_auth.Verify(c->pair->from, rbuf->data, len) == lvi::wire::AuthCheck::kOk) {
            std::vector<uint8_t> b(static_cast<const uint8_t*>(rbuf->data),
                                   static_cast<const uint8_t*>(rbuf->data) + len);
            g_auth.Sign(c->pair->to, b.data(), len);
            c->lcm->publish(c->pair->to, b.data(), static_cast<unsigned>(len));
          } else {
            if (g_auth.secure()) ++c->pair->unverified;
            c->lcm->publish(c->pair->to, rbuf->data, rbuf->data_size);
          }
          ++c->pair->forwarded;
        },
        &ctx[i]);
    s->setQueueCapacity(100000);
  }
  std::fprintf(stderr, "lvi_fault relay: forwarding, drop probability %g, seed %llu\n", drop,
               static_cast<unsigned long long>(seed));
  const double end = duration > 0 ? NowS() + duration : std::numeric_limits<double>::infinity();
  while (!g_stop.load() && NowS() < end) lcm.handleTimeout(50);
  json out;
  for (const RelayPair& r : relays) {
    out["relay"][r.from] = {{"to", r.to}, {"received", r.received}, {"forwarded", r.forwarded},
                            {"dropped", r.dropped}, {"unverified", r.unverified}};
  }
  out["drop_probability"] = drop;
  std::cout << out.dump() << std::endl;
  return 0;
}

// lcm-gen's decoders resize arrays to the length field before they check the buffer (-1 throws,
// 2^31 allocates 16 GB), so the layouts are checked first (lvi/wire_check.h, as the processes do).

// ---------------------------------------------------------------- state listener
// Raw subscription with the MAC and layout checks: the injectors also receive their own bad states.
struct StateListener {
  lvi::joint_state_t last{};
  lvi::joint_state_t scratch{};
  int64_t count = 0;
  void On(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const int len = static_cast<int>(rbuf->data_size);
    if (g_auth.Verify(channel, rbuf->data, len) != lvi::wire::AuthCheck::kOk) return;
    if (!lvi::JointStateLayoutOk(rbuf->data, len) || scratch.decode(rbuf->data, 0, len) != len) return;
    // Only the plant's own states: the same joint count as the first, finite, seq not going back.
    if (scratch.num_joints < 1 || scratch.seq < 0) return;
    if (count > 0 && (scratch.num_joints != last.num_joints || scratch.seq < last.seq)) return;
    for (std::size_t i = 0; i < scratch.q.size(); ++i) {
      if (!std::isfinite(scratch.q[i]) || !std::isfinite(scratch.qd[i])) return;
    }
    last = scratch;
    ++count;
  }
};

// ---------------------------------------------------------------- impostor
int RunImpostor(const std::string& url, const std::string& cmd_ch, int64_t session, double tau,
                double rate, double duration, int n) {
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  if (rate <= 0 || rate > 10000) throw std::runtime_error("--rate: expected (0, 10000] Hz");
  lvi::joint_command_t cmd{};
  cmd.session_id = session;
  cmd.num_joints = n;
  cmd.tau.assign(n, tau);
  int64_t sent = 0;
  const double period = 1.0 / rate;
  const double start = NowS();
  double next = start;
  while (!g_stop.load() && NowS() - start < duration) {
    cmd.seq = sent;
    cmd.state_seq = sent;
    cmd.utime = static_cast<int64_t>((NowS() - start) * 1e6);
    cmd.publish_wall_utime = WallUs();
    PublishMsg(lcm, cmd_ch, cmd);
    ++sent;
    next += period;
    const double wait = next - NowS();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
  }
  std::cout << json{{"impostor", {{"sent", sent}, {"session_id", session}, {"tau", tau}}}}.dump()
            << std::endl;
  return 0;
}

// ---------------------------------------------------------------- bad commands
std::vector<uint8_t> Encode(const lvi::joint_command_t& m) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}
std::vector<uint8_t> Encode(const lvi::joint_state_t& m) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

int RunBadCommands(const std::string& url, const std::string& state_ch, const std::string& cmd_ch,
                   int64_t session, int repeat, double warmup_s, double tail_s, const std::string& urdf) {
  const model::Model model = model::LoadUrdfFile(urdf);
  model::Data mdata(model);
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  if (repeat < 1) throw std::runtime_error("--repeat: expected >= 1");
  StateListener L;
  lcm.subscribe(state_ch, &StateListener::On, &L);
  const double t0 = NowS();
  while (L.count == 0 && !g_stop.load()) {
    if (NowS() - t0 > 10) throw std::runtime_error("no state on " + state_ch + " within 10 s");
    lcm.handleTimeout(50);
  }
  const int n = L.last.num_joints;
  if (n != model.nq) {
    throw std::runtime_error("expected " + std::to_string(model.nq) + " joints in the state, got " +
                             std::to_string(n));
  }
  int64_t seq = 0, good = 0, seen = L.count;
  Eigen::VectorXd q(n), qd(n);
  lvi::joint_command_t cmd{};
  cmd.session_id = session;
  cmd.num_joints = n;
  cmd.tau.assign(n, 0.0);
  // A good command: the plant's own hold law at the measured state, tau = g(q) - 10 qd.
  auto send_good = [&]() {
    cmd.session_id = session;
    cmd.num_joints = n;
    for (int i = 0; i < n; ++i) {
      q[i] = L.last.q[static_cast<std::size_t>(i)];
      qd[i] = L.last.qd[static_cast<std::size_t>(i)];
    }
    model::ComputeGravity(model, mdata, q);
    cmd.tau.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      cmd.tau[static_cast<std::size_t>(i)] =
          std::clamp(mdata.g[i] - 10.0 * qd[i], -model.tau_max[i], model.tau_max[i]);
    }
    cmd.seq = seq++;
    cmd.state_seq = L.last.seq;
    cmd.utime = L.last.utime;
    cmd.plant_session_id = L.last.plant_session_id;
    cmd.publish_wall_utime = WallUs();
    PublishMsg(lcm, cmd_ch, cmd);
    ++good;
  };
  // Answers every new state for `s` seconds.
  auto serve = [&](double s) {
    const double end = NowS() + s;
    while (!g_stop.load() && NowS() < end) {
      lcm.handleTimeout(5);
      if (L.count != seen) {
        seen = L.count;
        send_good();
      }
    }
  };
  serve(warmup_s);
  const std::vector<std::string> kinds = {
      "joint_count",  "nan",         "inf",          "session_zero", "foreign_session",
      "duplicate_seq", "stale_seq",  "truncated",    "fingerprint",  "length_lie",
      "garbage",      "huge",        "length_negative"};
  std::map<std::string, int64_t> sent;
  std::mt19937_64 rng(7);
  for (int r = 0; r < repeat && !g_stop.load(); ++r) {
    for (const std::string& k : kinds) {
      lvi::joint_command_t b = cmd;  // the last good command (session, seq, tau)
      b.publish_wall_utime = WallUs();
      bool raw = false;
      std::vector<uint8_t> bytes;
      if (k == "joint_count") {
        b.num_joints = n + 1;
        b.tau.assign(n + 1, 0.0);
        b.seq = seq++;
      } else if (k == "nan") {
        b.tau[n / 2] = std::numeric_limits<double>::quiet_NaN();
        b.seq = seq++;
      } else if (k == "inf") {
        b.tau[0] = -std::numeric_limits<double>::infinity();
        b.seq = seq++;
      } else if (k == "session_zero") {
        b.session_id = 0;
        b.seq = seq++;
      } else if (k == "foreign_session") {
        b.session_id = session + 1;
        b.seq = seq++;
      } else if (k == "duplicate_seq") {
        // b.seq is the seq of the last good command, already applied.
      } else if (k == "stale_seq") {
        b.seq = std::max<int64_t>(0, cmd.seq - 5);
      } else if (k == "huge") {
        b.tau[1] = 1e300;
        b.seq = seq++;
      } else {
        raw = true;
        b.seq = seq;  // decode fails: the plant never sees the seq
        bytes = Encode(b);
        if (k == "truncated") {
          bytes.resize(bytes.size() / 2);
        } else if (k == "fingerprint") {
          bytes[3] ^= 0x5a;
        } else if (k == "length_lie") {
          // claim 1e6 joints in the num_joints field
          const std::size_t off = lvi::kJointCommandNumJointsOffset;
          bytes[off] = 0x00; bytes[off + 1] = 0x0f; bytes[off + 2] = 0x42; bytes[off + 3] = 0x40;
        } else if (k == "length_negative") {
          const std::size_t off = lvi::kJointCommandNumJointsOffset;  // num_joints = -1
          bytes[off] = 0xff; bytes[off + 1] = 0xff; bytes[off + 2] = 0xff; bytes[off + 3] = 0xff;
        } else {  // garbage
          bytes.resize(40);
          for (auto& x : bytes) x = static_cast<uint8_t>(rng());
        }
      }
      if (raw) {
        PublishBytes(lcm, cmd_ch, bytes);
      } else {
        PublishMsg(lcm, cmd_ch, b);
        if (k == "huge") cmd.seq = b.seq;  // accepted (finite): it becomes the last applied
      }
      ++sent[k];
      serve(0.02);  // keep the plant fed between bad messages (watchdog 20 ms)
    }
  }
  serve(tail_s);
  json out;
  out["sent"] = sent;
  out["good_sent"] = good;
  out["session_id"] = session;
  out["last_state"] = {{"seq", L.last.seq},
                       {"mode", L.last.mode},
                       {"active_session_id", L.last.active_session_id},
                       {"rejected_commands", L.last.rejected_commands},
                       {"last_command_seq", L.last.last_command_seq}};
  out["states_seen"] = L.count;
  std::cout << out.dump() << std::endl;
  return 0;
}

// ---------------------------------------------------------------- bad states
int RunBadStates(const std::string& url, const std::string& state_ch, int repeat, double wait_s,
                 double spacing_s) {
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  StateListener L;
  lcm.subscribe(state_ch, &StateListener::On, &L);
  const double t0 = NowS();
  while (L.count == 0 && !g_stop.load()) {
    if (NowS() - t0 > 10) throw std::runtime_error("no state on " + state_ch + " within 10 s");
    lcm.handleTimeout(50);
  }
  HandleFor(lcm, wait_s);
  const std::vector<std::string> kinds = {"joint_count", "nan", "inf", "duplicate",
                                          "out_of_order", "negative_seq", "truncated",
                                          "fingerprint", "length_lie", "length_negative"};
  std::map<std::string, int64_t> sent;
  for (int r = 0; r < repeat && !g_stop.load(); ++r) {
    for (const std::string& k : kinds) {
      HandleFor(lcm, spacing_s);
      lvi::joint_state_t s = L.last;  // the newest real state
      s.publish_wall_utime = WallUs();
      const int n = s.num_joints;
      bool raw = false;
      std::vector<uint8_t> bytes;
      if (k == "joint_count") {
        s.num_joints = n + 1;
        s.q.push_back(0.0); s.qd.push_back(0.0); s.tau.push_back(0.0);
      } else if (k == "nan") {
        s.q[1] = std::numeric_limits<double>::quiet_NaN();
      } else if (k == "inf") {
        s.qd[2] = std::numeric_limits<double>::infinity();
      } else if (k == "duplicate") {
        // an exact copy of the newest state: one of the two is a duplicate
      } else if (k == "out_of_order") {
        s.seq = std::max<int64_t>(0, s.seq - 50);
      } else if (k == "negative_seq") {
        s.seq = -3;
      } else {
        raw = true;
        bytes = Encode(s);
        const std::size_t off = lvi::kJointStateNumJointsOffset;
        if (k == "truncated") {
          bytes.resize(bytes.size() / 3);
        } else if (k == "length_lie") {  // claim 1e6 joints
          bytes[off] = 0x00; bytes[off + 1] = 0x0f; bytes[off + 2] = 0x42; bytes[off + 3] = 0x40;
        } else if (k == "length_negative") {  // num_joints = -1
          bytes[off] = 0xff; bytes[off + 1] = 0xff; bytes[off + 2] = 0xff; bytes[off + 3] = 0xff;
        } else {
          bytes[5] ^= 0x33;  // fingerprint
        }
      }
      if (raw) PublishBytes(lcm, state_ch, bytes);
      else PublishMsg(lcm, state_ch, s);
      ++sent[k];
    }
  }
  std::cout << json{{"sent", sent}, {"states_seen", L.count}}.dump() << std::endl;
  return 0;
}

// ---------------------------------------------------------------- snapshot
int RunSnapshot(const std::string& url, const std::string& state_ch, double timeout) {
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  StateListener L;
  lcm.subscribe(state_ch, &StateListener::On, &L);
  const double t0 = NowS();
  while (L.count == 0 && !g_stop.load()) {
    if (NowS() - t0 > timeout) throw std::runtime_error("no state on " + state_ch + " within the timeout");
    lcm.handleTimeout(50);
  }
  for (std::size_t i = 0; i < L.last.q.size(); ++i) {
    std::printf(i ? ",%.17g" : "%.17g", L.last.q[i]);
  }
  std::printf("\n");
  return 0;
}

// ---------------------------------------------------------------- resume scenario
int RunResumeScenario(const std::string& path, const std::string& qtext, const std::string& out_path) {
  // The plan is control::PlanResume's (the same as lvi_controller --resume); this writes it as a
  // scenario file: the original file with q0, duration, name, urdf and [line] replaced.
  const control::Scenario sc = control::LoadScenarioFile(path);
  const model::Model m = control::LoadScenarioModel(sc);
  const std::vector<double> qv = ParseList(qtext, "--q");
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(qv.data(), static_cast<Eigen::Index>(qv.size()));
  const control::ResumePlan plan = control::PlanResume(m, sc, q);
  const control::Scenario& r = plan.scenario;
  const Eigen::Vector3d& p = plan.start;
  const Eigen::Vector3d& end = plan.end;
  const Eigen::Vector3d& delta = r.line_delta;
  const double duration = r.duration;

  toml::table t = toml::parse_file(path);
  toml::array q0;
  for (double x : qv) q0.push_back(x);
  t.insert_or_assign("q0", q0);
  t.insert_or_assign("duration", duration);
  t.insert_or_assign("name", r.name);
  t.insert_or_assign("urdf", sc.urdf);  // absolute: the new file may live elsewhere
  toml::table line;
  line.insert_or_assign("start", "fk");
  line.insert_or_assign("delta", toml::array{delta.x(), delta.y(), delta.z()});
  t.insert_or_assign("line", line);
  std::ofstream f(out_path);
  if (!f) throw std::runtime_error("--out: cannot write \"" + out_path + "\"");
  f << t << "\n";
  f.close();
  if (!f) throw std::runtime_error("--out: error writing \"" + out_path + "\"");
  std::cout << json{{"q", qv}, {"start", {p.x(), p.y(), p.z()}}, {"end", {end.x(), end.y(), end.z()}},
                    {"remaining_m", plan.remaining_m}, {"original_length_m", plan.original_length_m},
                    {"duration", duration}}
                   .dump()
            << std::endl;
  return 0;
}

// ---------------------------------------------------------------- analyze
int RunAnalyze(const std::string& log_path, const std::string& urdf, const std::string& state_ch,
               const std::string& cmd_ch, const std::string& status_ch) {
  const model::Model m = model::LoadUrdfFile(urdf);
  lcm::LogFile log(log_path, "r");
  if (!log.good()) throw std::runtime_error("--log: cannot read \"" + log_path + "\"");
  struct Session {
    int64_t commands = 0, first_seq = -1, last_seq = -1;
    double first_recv = 0, last_recv = 0;
    std::vector<double> first_tau, last_tau;
    double max_tau_step = 0;  // max over ticks of max_j |tau_k - tau_{k-1}|, N*m
    double max_tau_step_first_100 = 0;
    std::vector<double> prev_tau;
  };
  std::map<int64_t, Session> sessions;
  std::vector<int64_t> session_order;
  int64_t states = 0, decode_errors = 0, unauthenticated = 0;
  int64_t t_first = -1;
  double last_state_recv = 0, last_cmd_recv = 0;
  std::map<int64_t, int64_t> active_sessions;  // active_session_id -> states
  std::map<int32_t, int64_t> modes;
  // Watchdog: plant time of the last state whose last_command_seq changed, and transitions.
  int64_t last_apply_utime = -1, prev_last_cmd = -2, prev_active = 0;
  int32_t prev_mode = -1;
  json transitions = json::array();
  json takeovers = json::array();
  std::vector<double> last_state_tau;
  double max_excess = 0, min_margin = std::numeric_limits<double>::infinity();
  double max_abs_qd_ratio = 0;
  double ee_max = 0, last_ee = 0;
  std::vector<double> last_ee_pos;
  std::map<int64_t, double> ee_max_by_session;
  struct StatusSeen {  // per session, from its control_status_t messages
    std::vector<double> first_ref, last_ref, first_pos;
    int64_t first_state_seq = -1;  // the state its first status answered
  };
  std::map<int64_t, StatusSeen> status_by_session;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (t_first < 0) t_first = ev->timestamp;
    const double tr = (ev->timestamp - t_first) * 1e-6;
    // With --key-file only authenticated messages count (the processes dropped the others).
    if ((ev->channel == state_ch || ev->channel == cmd_ch || ev->channel == status_ch) &&
        g_auth.Verify(ev->channel, ev->data, ev->datalen) != lvi::wire::AuthCheck::kOk) {
      ++unauthenticated;
      continue;
    }
    if (ev->channel == state_ch) {
      lvi::joint_state_t s{};
      if (!lvi::JointStateLayoutOk(ev->data, ev->datalen) || s.decode(ev->data, 0, ev->datalen) < 0 ||
          s.num_joints != m.nq) {
        ++decode_errors;
        continue;
      }
      ++states;
      last_state_recv = tr;
      ++active_sessions[s.active_session_id];
      ++modes[s.mode];
      for (int i = 0; i < m.nq; ++i) {
        const double q = s.q[i];
        max_excess = std::max({max_excess, m.q_min[i] - q, q - m.q_max[i]});
        min_margin = std::min({min_margin, q - m.q_min[i], m.q_max[i] - q});
        max_abs_qd_ratio = std::max(max_abs_qd_ratio, std::abs(s.qd[i]) / m.qd_max[i]);
      }
      if (s.last_command_seq != prev_last_cmd || s.active_session_id != prev_active) {
        if (s.mode == lvi::joint_state_t::MODE_RUNNING) last_apply_utime = s.utime;
      }
      if (prev_mode == lvi::joint_state_t::MODE_RUNNING && s.mode == lvi::joint_state_t::MODE_SAFE) {
        transitions.push_back({{"plant_time_s", s.utime * 1e-6},
                               {"recv_time_s", tr},
                               {"since_last_applied_command_ms", (s.utime - last_apply_utime) * 1e-3},
                               {"since_last_command_received_ms", (tr - last_cmd_recv) * 1e3}});
      }
      prev_last_cmd = s.last_command_seq;
      prev_active = s.active_session_id;
      prev_mode = s.mode;
      last_state_tau = s.tau;
    } else if (ev->channel == cmd_ch) {
      lvi::joint_command_t c{};
      if (!lvi::JointCommandLayoutOk(ev->data, ev->datalen) || c.decode(ev->data, 0, ev->datalen) < 0 ||
          c.num_joints != m.nq) {
        ++decode_errors;
        continue;
      }
      bool finite = true;
      for (double x : c.tau) finite = finite && std::isfinite(x);
      if (!finite) continue;
      last_cmd_recv = tr;
      auto it = sessions.find(c.session_id);
      if (it == sessions.end()) {
        it = sessions.emplace(c.session_id, Session{}).first;
        session_order.push_back(c.session_id);
        Session& ns = it->second;
        ns.first_recv = tr;
        ns.first_seq = c.seq;
        ns.first_tau = c.tau;
        if (session_order.size() > 1 && !last_state_tau.empty()) {
          double jump = 0;
          json per;
          for (int i = 0; i < m.nq; ++i) {
            const double d = c.tau[i] - last_state_tau[i];
            per.push_back(d);
            jump = std::max(jump, std::abs(d));
          }
          takeovers.push_back({{"session_id", c.session_id}, {"recv_time_s", tr},
                               {"first_tau_minus_applied_tau_nm", per},
                               {"max_abs_jump_nm", jump}});
        }
      }
      Session& S = it->second;
      if (!S.prev_tau.empty()) {
        double step = 0;
        for (int i = 0; i < m.nq; ++i) step = std::max(step, std::abs(c.tau[i] - S.prev_tau[i]));
        S.max_tau_step = std::max(S.max_tau_step, step);
        if (S.commands < 100) S.max_tau_step_first_100 = std::max(S.max_tau_step_first_100, step);
      }
      S.prev_tau = c.tau;
      ++S.commands;
      S.last_seq = c.seq;
      S.last_recv = tr;
      S.last_tau = c.tau;
    } else if (ev->channel == status_ch) {
      lvi::control_status_t st{};
      bool ok = false;
      try {
        ok = st.decode(ev->data, 0, ev->datalen) == ev->datalen;
      } catch (const std::exception&) {
        ok = false;
      }
      if (!ok) { ++decode_errors; continue; }
      if (!std::isfinite(st.ee_error)) continue;
      ee_max = std::max(ee_max, st.ee_error);
      ee_max_by_session[st.session_id] = std::max(ee_max_by_session[st.session_id], st.ee_error);
      last_ee = st.ee_error;
      last_ee_pos = {st.ee_position[0], st.ee_position[1], st.ee_position[2]};
      StatusSeen& seen = status_by_session[st.session_id];
      seen.last_ref = {st.ee_reference[0], st.ee_reference[1], st.ee_reference[2]};
      if (seen.first_ref.empty()) {
        seen.first_ref = seen.last_ref;
        seen.first_pos = last_ee_pos;
        seen.first_state_seq = st.state_seq;
      }
    }
  }
  json out;
  json js = json::array();
  for (int64_t id : session_order) {
    const Session& S = sessions[id];
    js.push_back({{"session_id", id}, {"commands", S.commands}, {"first_seq", S.first_seq},
                  {"last_seq", S.last_seq}, {"first_recv_s", S.first_recv}, {"last_recv_s", S.last_recv},
                  {"max_tau_step_nm", S.max_tau_step},
                  {"max_tau_step_first_100_nm", S.max_tau_step_first_100},
                  {"ee_error_max_m", ee_max_by_session.count(id) ? ee_max_by_session[id] : 0.0}});
    const auto seen = status_by_session.find(id);
    if (seen != status_by_session.end()) {
      js.back()["first_ee_reference_m"] = seen->second.first_ref;
      js.back()["last_ee_reference_m"] = seen->second.last_ref;
      js.back()["first_ee_position_m"] = seen->second.first_pos;
      js.back()["first_state_seq"] = seen->second.first_state_seq;
    }
  }
  out["sessions"] = js;
  out["states"] = states;
  out["decode_errors"] = decode_errors;
  out["unauthenticated"] = unauthenticated;
  json as = json::object();
  for (const auto& [id, cnt] : active_sessions) as[std::to_string(id)] = cnt;
  out["states_by_active_session"] = as;
  json ms = json::object();
  for (const auto& [md, cnt] : modes) ms[std::to_string(md)] = cnt;
  out["states_by_mode"] = ms;
  out["safe_transitions"] = transitions;
  out["takeovers"] = takeovers;
  out["position_limit_max_excess_rad"] = max_excess;
  out["position_limit_min_margin_rad"] = min_margin;
  out["max_abs_qd_over_limit"] = max_abs_qd_ratio;
  out["last_state_recv_s"] = last_state_recv;
  out["last_command_recv_s"] = last_cmd_recv;
  out["commands_after_last_state_ms"] = (last_cmd_recv - last_state_recv) * 1e3;
  out["ee_error_max_m"] = ee_max;
  out["ee_error_last_m"] = last_ee;
  out["ee_position_last_m"] = last_ee_pos;
  std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace
}  // namespace lvi::tools

int main(int argc, char** argv) {
  using namespace lvi::tools;
  CLI::App app{"lvi_fault: fault injection (relay with drops, impostor controller, bad commands and "
               "states) and fault analysis of lvictl event logs"};
  app.require_subcommand(1);
  std::string url, state_ch = lvi::kStateChannel, cmd_ch = lvi::kCommandChannel,
                   status_ch = lvi::kStatusChannel;
  std::string key_file;
  auto common = [&](CLI::App* s, bool lcm_flags) {
    if (lcm_flags) s->add_option("--lcm-url", url, "LCM URL (default: LCM_DEFAULT_URL)");
    s->add_option("--key-file", key_file,
                  "sign what is published and verify what is read with this key (default: no "
                  "key: nothing signed, nothing verified)");
    s->add_option("--state-channel", state_ch)->capture_default_str();
    s->add_option("--command-channel", cmd_ch)->capture_default_str();
    s->add_option("--status-channel", status_ch)->capture_default_str();
  };
  std::vector<std::string> pairs;
  double drop = 0.0, duration = 0.0;
  uint64_t seed = 1;
  auto* relay = app.add_subcommand("relay", "forward channels, dropping a share of the messages");
  common(relay, true);
  relay->add_option("--pair", pairs, "FROM:TO channel pair (repeatable)")->required();
  relay->add_option("--drop", drop, "drop probability in [0, 1]")->check(CLI::Range(0.0, 1.0));
  relay->add_option("--seed", seed, "random seed")->capture_default_str();
  relay->add_option("--duration", duration, "stop after S s (0 = until a signal)")->check(CLI::NonNegativeNumber);

  int64_t session = 0x5eedbad;
  double tau = 50.0, rate = 1000.0, imp_duration = 2.0;
  int n = 6;
  auto* imp = app.add_subcommand("impostor", "a second controller on the command channel");
  common(imp, true);
  imp->add_option("--session", session, "session id")->capture_default_str();
  imp->add_option("--tau", tau, "torque on every joint, N*m")->capture_default_str();
  imp->add_option("--rate", rate, "Hz")->capture_default_str();
  imp->add_option("--duration", imp_duration, "s")->check(CLI::PositiveNumber)->capture_default_str();
  imp->add_option("--num-joints", n, "joints")->check(CLI::Range(1, 64))->capture_default_str();

  std::string urdf = lvi::paths::DefaultUrdf();
  int repeat = 5;
  double warmup = 0.5, tail = 0.5, spacing = 0.05, wait_s = 0.5;
  int64_t bc_session = 4242;
  auto* bc = app.add_subcommand("bad-commands", "be a plant's controller and send bad commands");
  common(bc, true);
  bc->add_option("--session", bc_session, "session id of the good commands")->capture_default_str();
  bc->add_option("--repeat", repeat, "rounds of every bad kind")->capture_default_str();
  bc->add_option("--warmup", warmup, "s of good commands first")->capture_default_str();
  bc->add_option("--tail", tail, "s of good commands at the end")->capture_default_str();
  bc->add_option("--urdf", urdf, "URDF of the plant's arm (hold law of the good commands)")->capture_default_str();

  int bs_repeat = 5;
  auto* bs = app.add_subcommand("bad-states", "publish bad states next to a running plant");
  common(bs, true);
  bs->add_option("--repeat", bs_repeat, "rounds of every bad kind")->capture_default_str();
  bs->add_option("--wait", wait_s, "s to wait after the first state")->capture_default_str();
  bs->add_option("--spacing", spacing, "s between bad messages")->capture_default_str();

  double snap_timeout = 5.0;
  auto* snap = app.add_subcommand("snapshot", "print one state's q");
  common(snap, true);
  snap->add_option("--timeout", snap_timeout, "s")->capture_default_str();

  std::string scenario, qtext, out_path;
  auto* rs = app.add_subcommand("resume-scenario", "a scenario finishing a line from a measured q");
  rs->add_option("--scenario", scenario, "original scenario")->required();
  rs->add_option("--q", qtext, "measured q, comma-separated")->required();
  rs->add_option("--out", out_path, "scenario to write")->required();

  HostileOptions ho;
  auto* ho_cmd = app.add_subcommand(
      "hostile", "publish hostile traffic without the key: garbage, forgeries, replays (see hostile.h)");
  common(ho_cmd, true);
  ho_cmd->add_option("--capture", ho.capture_s, "s of genuine traffic to capture first")->capture_default_str();
  ho_cmd->add_option("--duration", ho.duration_s, "s of hostile traffic")->check(CLI::PositiveNumber)->capture_default_str();
  ho_cmd->add_option("--rate", ho.rate_hz, "messages per second")->capture_default_str();
  ho_cmd->add_option("--seed", ho.seed, "random seed")->capture_default_str();
  ho_cmd->add_flag("--flood", ho.flood_only, "only random command-sized bytes (load measurement)");

  std::string log_path;
  auto* an = app.add_subcommand("analyze", "fault figures from an lvi_logger event log");
  common(an, false);
  an->add_option("--log", log_path, "events.lcmlog")->required();
  an->add_option("--urdf", urdf, "URDF with the limits")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "lvi_fault: %s\n", e.what());
    return 2;
  }
  try {
    if (!key_file.empty()) g_auth = lvi::wire::Authenticator(lvi::wire::LoadKeyFile(key_file));
    InstallSignals();
    if (*relay) return RunRelay(url, pairs, drop, seed, duration);
    if (*imp) return RunImpostor(url, cmd_ch, session, tau, rate, imp_duration, n);
    if (*bc) return RunBadCommands(url, state_ch, cmd_ch, bc_session, repeat, warmup, tail, urdf);
    if (*bs) return RunBadStates(url, state_ch, bs_repeat, wait_s, spacing);
    if (*snap) return RunSnapshot(url, state_ch, snap_timeout);
    if (*rs) return RunResumeScenario(scenario, qtext, out_path);
    if (*ho_cmd) {
      ho.lcm_url = url;
      ho.state_channel = state_ch;
      ho.command_channel = cmd_ch;
      ho.status_channel = status_ch;
      return RunHostile(ho);
    }
    if (*an) return RunAnalyze(log_path, urdf, state_ch, cmd_ch, status_ch);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lvi_fault: %s\n", e.what());
    return 2;
  }
  return 2;
}
