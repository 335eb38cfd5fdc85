// lvi_fault bad-states [--repeat R] [--wait S] [--spacing S]
//   Publishes bad states on the state channel next to a running plant: wrong joint count, NaN,
//   Inf, duplicate, out-of-order and negative seq, truncated, wrong fingerprint, and length
//   fields that lie (1e6 joints, -1 joints). Prints {"sent": {kind: n}, "states_seen"}.
#include <algorithm>
#include <iostream>
#include <limits>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "lvi/joint_state_t.hpp"
#include "lvi/wire_check.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct BadStateOptions {
  int repeat = 5;
  double wait = 0.5, spacing = 0.05;
};

const std::vector<std::string>& Kinds() {
  static const std::vector<std::string> kinds = {
      "joint_count", "nan",       "inf",         "duplicate",  "out_of_order",
      "negative_seq", "truncated", "fingerprint", "length_lie", "length_negative"};
  return kinds;
}

// Message-level kinds (false for the byte-level ones).
bool MakeBadMessage(const std::string& k, lvi::joint_state_t& s) {
  if (k == "joint_count") {
    s.num_joints += 1;
    s.q.push_back(0.0);
    s.qd.push_back(0.0);
    s.tau.push_back(0.0);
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
    return false;
  }
  return true;
}

std::vector<uint8_t> MakeBadBytes(const std::string& k, const lvi::joint_state_t& s) {
  std::vector<uint8_t> bytes = Encode(s);
  if (k == "truncated") {
    bytes.resize(bytes.size() / 3);
  } else if (k == "length_lie") {
    PutNumJoints(bytes, lvi::kJointStateNumJointsOffset, 1000000);
  } else if (k == "length_negative") {
    PutNumJoints(bytes, lvi::kJointStateNumJointsOffset, -1);
  } else {
    bytes[5] ^= 0x33;  // fingerprint
  }
  return bytes;
}

int RunBadStates(const CommonOptions& c, const BadStateOptions& o) {
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  StateListener states(lcm, c.state_ch);
  states.WaitFirst(10, "no state on " + c.state_ch + " within 10 s");
  HandleFor(lcm, o.wait);
  std::map<std::string, int64_t> sent;
  for (int r = 0; r < o.repeat && !Stopped(); ++r) {
    for (const std::string& k : Kinds()) {
      HandleFor(lcm, o.spacing);
      lvi::joint_state_t s = states.last();  // the newest real state
      s.publish_wall_utime = WallUs();
      if (MakeBadMessage(k, s)) {
        PublishMsg(lcm, c.state_ch, s);
      } else {
        PublishBytes(lcm, c.state_ch, MakeBadBytes(k, s));
      }
      ++sent[k];
    }
  }
  std::cout << nlohmann::json{{"sent", sent}, {"states_seen", states.count()}}.dump() << std::endl;
  return 0;
}

}  // namespace

Subcommand AddBadStates(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<BadStateOptions>();
  CLI::App* s = app.add_subcommand("bad-states", "publish bad states next to a running plant");
  AddCommonOptions(s, c, true);
  s->add_option("--repeat", o->repeat, "rounds of every bad kind")->capture_default_str();
  s->add_option("--wait", o->wait, "s to wait after the first state")->capture_default_str();
  s->add_option("--spacing", o->spacing, "s between bad messages")->capture_default_str();
  return {s, [&c, o] { return RunBadStates(c, *o); }};
}

}  // namespace lvi::tools::fault
