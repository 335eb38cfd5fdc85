// lvi_fault bad-commands [--session ID] [--repeat R] [--warmup S] [--tail S] [--urdf FILE]
//   Acts as the controller of a plant running alone in real time (answers every state with the
//   plant's own hold law, tau = g(q) - 10 qd) and slips hand-written bad commands between the
//   good ones: wrong joint count, NaN, Inf, session 0, a foreign session, duplicate and stale seq,
//   truncated bytes, wrong fingerprint, lying length fields (1e6 and -1 joints), garbage, and huge
//   torques. Prints what it sent per kind and the last state it saw.
#include <algorithm>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/paths/paths.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/wire_check.h"
#include "model/arm_model.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct BadCommandOptions {
  int64_t session = 4242;
  int repeat = 5;
  double warmup = 0.5, tail = 0.5;
  std::string urdf = lvi::paths::DefaultUrdf();
};

const std::vector<std::string>& Kinds() {
  static const std::vector<std::string> kinds = {
      "joint_count",   "nan",       "inf",       "session_zero", "foreign_session",
      "duplicate_seq", "stale_seq", "truncated", "fingerprint",  "length_lie",
      "garbage",       "huge",      "length_negative"};
  return kinds;
}

// The controller side: the hold law's good commands answering each new state.
class GoodController {
 public:
  GoodController(lcm::LCM& lcm, const StateListener& states, const model::Model& model,
                 const std::string& channel, int64_t session)
      : lcm_(lcm), states_(states), model_(model), data_(model), channel_(channel),
        q_(model.nq), qd_(model.nq) {
    cmd_.session_id = session;
    cmd_.num_joints = model.nq;
    cmd_.tau.assign(static_cast<std::size_t>(model.nq), 0.0);
    seen_ = states.count();
  }
  void SendGood() {
    const lvi::joint_state_t& s = states_.last();
    const int n = model_.nq;
    for (int i = 0; i < n; ++i) {
      q_[i] = s.q[static_cast<std::size_t>(i)];
      qd_[i] = s.qd[static_cast<std::size_t>(i)];
    }
    model::ComputeGravity(model_, data_, q_);
    for (int i = 0; i < n; ++i) {
      cmd_.tau[static_cast<std::size_t>(i)] =
          std::clamp(data_.g[i] - 10.0 * qd_[i], -model_.tau_max[i], model_.tau_max[i]);
    }
    cmd_.seq = seq_++;
    cmd_.state_seq = s.seq;
    cmd_.utime = s.utime;
    cmd_.plant_session_id = s.plant_session_id;
    cmd_.publish_wall_utime = WallUs();
    PublishMsg(lcm_, channel_, cmd_);
    ++good_;
  }
  // Answers every new state for `seconds`.
  void Serve(double seconds) {
    const double end = NowS() + seconds;
    while (!Stopped() && NowS() < end) {
      lcm_.handleTimeout(5);
      if (states_.count() != seen_) {
        seen_ = states_.count();
        SendGood();
      }
    }
  }
  // Waits, without answering, until a state says the plant applied command `seq` (or `timeout`
  // s pass): a good answer to a state already queued would otherwise replace that command before
  // the plant's next step, and the plant would never apply it.
  void AwaitApplied(int64_t seq, double timeout) {
    const double end = NowS() + timeout;
    while (!Stopped() && NowS() < end && states_.last().last_command_seq < seq) lcm_.handleTimeout(1);
    seen_ = states_.count();
  }
  lvi::joint_command_t& last_command() { return cmd_; }
  int64_t NextSeq() { return seq_++; }
  int64_t seq() const { return seq_; }
  int64_t good() const { return good_; }

 private:
  lcm::LCM& lcm_;
  const StateListener& states_;
  const model::Model& model_;
  model::Data data_;
  std::string channel_;
  Eigen::VectorXd q_, qd_;
  lvi::joint_command_t cmd_{};
  int64_t seq_ = 0, good_ = 0, seen_ = 0;
};

// Message-level kinds: a decodable command with one thing wrong. Returns false for the
// byte-level kinds.
bool MakeBadMessage(const std::string& k, GoodController& ctl, int64_t session, int n,
                    lvi::joint_command_t& b) {
  if (k == "joint_count") {
    b.num_joints = n + 1;
    b.tau.assign(static_cast<std::size_t>(n + 1), 0.0);
  } else if (k == "nan") {
    b.tau[static_cast<std::size_t>(n / 2)] = std::numeric_limits<double>::quiet_NaN();
  } else if (k == "inf") {
    b.tau[0] = -std::numeric_limits<double>::infinity();
  } else if (k == "session_zero") {
    b.session_id = 0;
  } else if (k == "foreign_session") {
    b.session_id = session + 1;
  } else if (k == "duplicate_seq") {
    return true;  // b.seq is the seq of the last good command, already applied
  } else if (k == "stale_seq") {
    b.seq = std::max<int64_t>(0, ctl.last_command().seq - 5);
    return true;
  } else if (k == "huge") {
    b.tau[1] = 1e300;
  } else {
    return false;
  }
  b.seq = ctl.NextSeq();
  return true;
}

// Byte-level kinds: an encoding that must fail the layout or decode checks.
std::vector<uint8_t> MakeBadBytes(const std::string& k, lvi::joint_command_t b, int64_t seq,
                                  std::mt19937_64& rng) {
  b.seq = seq;  // decode fails: the plant never sees the seq
  std::vector<uint8_t> bytes = Encode(b);
  if (k == "truncated") {
    bytes.resize(bytes.size() / 2);
  } else if (k == "fingerprint") {
    bytes[lvi::kFingerprintBytes / 2 - 1] ^= 0x5a;  // a byte of the type hash
  } else if (k == "length_lie") {
    PutNumJoints(bytes, lvi::kJointCommandNumJointsOffset, 1000000);
  } else if (k == "length_negative") {
    PutNumJoints(bytes, lvi::kJointCommandNumJointsOffset, -1);
  } else {  // garbage
    bytes.resize(40);
    for (auto& x : bytes) x = static_cast<uint8_t>(rng());
  }
  return bytes;
}

nlohmann::json LastStateJson(const lvi::joint_state_t& s) {
  return {{"seq", s.seq},
          {"mode", s.mode},
          {"active_session_id", s.active_session_id},
          {"rejected_commands", s.rejected_commands},
          {"last_command_seq", s.last_command_seq}};
}

int RunBadCommands(const CommonOptions& c, const BadCommandOptions& o) {
  const model::Model model = model::LoadUrdfFile(o.urdf);
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  if (o.repeat < 1) throw std::runtime_error("--repeat: expected >= 1");
  StateListener states(lcm, c.state_ch);
  states.WaitFirst(10, "no state on " + c.state_ch + " within 10 s");
  const int n = states.last().num_joints;
  if (n != model.nq) {
    throw std::runtime_error("expected " + std::to_string(model.nq) + " joints in the state, got " +
                             std::to_string(n));
  }
  GoodController ctl(lcm, states, model, c.cmd_ch, o.session);
  ctl.Serve(o.warmup);
  std::map<std::string, int64_t> sent;
  std::mt19937_64 rng(7);
  for (int r = 0; r < o.repeat && !Stopped(); ++r) {
    for (const std::string& k : Kinds()) {
      lvi::joint_command_t b = ctl.last_command();  // the last good command (session, seq, tau)
      b.publish_wall_utime = WallUs();
      if (MakeBadMessage(k, ctl, o.session, n, b)) {
        PublishMsg(lcm, c.cmd_ch, b);
        if (k == "huge") {  // accepted (finite), clamped: each one must be applied at least once
          ctl.last_command().seq = b.seq;
          ctl.AwaitApplied(b.seq, 0.015);  // within the plant's 20 ms watchdog
        }
      } else {
        PublishBytes(lcm, c.cmd_ch, MakeBadBytes(k, b, ctl.seq(), rng));
      }
      ++sent[k];
      ctl.Serve(0.02);  // keep the plant fed between bad messages (watchdog 20 ms)
    }
  }
  ctl.Serve(o.tail);
  nlohmann::json out;
  out["sent"] = sent;
  out["good_sent"] = ctl.good();
  out["session_id"] = o.session;
  out["last_state"] = LastStateJson(states.last());
  out["states_seen"] = states.count();
  std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace

Subcommand AddBadCommands(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<BadCommandOptions>();
  CLI::App* s = app.add_subcommand("bad-commands", "be a plant's controller and send bad commands");
  AddCommonOptions(s, c, true);
  s->add_option("--session", o->session, "session id of the good commands")->capture_default_str();
  s->add_option("--repeat", o->repeat, "rounds of every bad kind")->capture_default_str();
  s->add_option("--warmup", o->warmup, "s of good commands first")->capture_default_str();
  s->add_option("--tail", o->tail, "s of good commands at the end")->capture_default_str();
  s->add_option("--urdf", o->urdf, "URDF of the plant's arm (hold law of the good commands)")
      ->capture_default_str();
  return {s, [&c, o] { return RunBadCommands(c, *o); }};
}

}  // namespace lvi::tools::fault
