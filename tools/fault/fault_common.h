#pragma once
// What the lvi_fault subcommands share (tools/fault/*.cc, one file per subcommand; lvi_fault.cc
// dispatches): the common options, the key, signal handling, publishing, the state listener.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_publish.h"
#include "lvi/wire_view.h"

namespace lvi::tools::fault {

// --lcm-url, --key-file and the three --*-channel flags (defaults from lvi/channels.h).
struct CommonOptions {
  std::string url;
  std::string key_file;
  std::string state_ch, cmd_ch, status_ch;
  CommonOptions();
};
void AddCommonOptions(CLI::App* sub, CommonOptions& c, bool lcm_flags);

// A subcommand: its CLI11 node (set up by its Add* function) and what runs when it is chosen.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
// One per file: tools/fault/<name>.cc.
Subcommand AddRelay(CLI::App& app, CommonOptions& c);
Subcommand AddImpostor(CLI::App& app, CommonOptions& c);
Subcommand AddBadCommands(CLI::App& app, CommonOptions& c);
Subcommand AddBadStates(CLI::App& app, CommonOptions& c);
Subcommand AddSnapshot(CLI::App& app, CommonOptions& c);
Subcommand AddResumeScenario(CLI::App& app, CommonOptions& c);
Subcommand AddHostile(CLI::App& app, CommonOptions& c);
Subcommand AddAnalyze(CLI::App& app, CommonOptions& c);
Subcommand AddWireAttack(CLI::App& app, CommonOptions& c);
Subcommand AddReplay(CLI::App& app, CommonOptions& c);

// --key-file: what lvi_fault publishes is signed with it and what it reads is verified with it
// (lvi/wire_auth.h). Without a key nothing is signed (the MAC stays zero: a stranger's traffic,
// which every lvictl process with a key drops) and nothing is verified.
const wire::Authenticator& Auth();
void SetKeyFile(const std::string& key_file);  // no-op for ""; throws wire::KeyError

// SIGINT/SIGTERM set the stop flag.
void InstallSignals();
bool Stopped();

double NowS();    // monotonic, s (common/clock/clock.h)
int64_t WallUs();  // CLOCK_REALTIME, us since the epoch

// An lcm::LCM on `url`; throws std::runtime_error naming the URL when it cannot be opened.
lcm::LCM& OpenLcm(std::optional<lcm::LCM>& slot, const std::string& url);

// Handles LCM traffic for up to `seconds` (returns early on a signal).
void HandleFor(lcm::LCM& lcm, double seconds);

template <class Msg>
int PublishMsg(lcm::LCM& lcm, const std::string& channel, const Msg& msg) {
  std::vector<uint8_t> buf;
  return wire::PublishSigned(lcm, Auth(), channel, msg, buf);
}
// Raw bytes signed as they are (a key holder's own malformed message: it passes the MAC and
// must be stopped by the checks after it). Too short to carry a MAC: sent unchanged.
int PublishBytes(lcm::LCM& lcm, const std::string& channel, std::vector<uint8_t> bytes);

// lcm-gen's encoding of a message, unsigned (the caller corrupts it, then PublishBytes).
template <class Msg>
std::vector<uint8_t> Encode(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

// Writes `n` big-endian into the num_joints field at `offset` (lvi/wire_check.h offsets): the
// lying length fields of bad-commands and bad-states.
void PutNumJoints(std::vector<uint8_t>& bytes, int offset, int32_t n);

// Subscribes to the state channel and keeps the newest of the plant's own states: read through
// lvi::wire::StateReader (MAC, layout, decode, finite), the joint count of the first one, seq not
// negative and not going back (the injectors also receive their own bad states).
class StateListener {
 public:
  StateListener(lcm::LCM& lcm, const std::string& channel);
  ~StateListener();
  StateListener(const StateListener&) = delete;
  StateListener& operator=(const StateListener&) = delete;
  // Handles traffic until the first state; throws std::runtime_error after `timeout` s.
  void WaitFirst(double timeout, const std::string& what);
  const lvi::joint_state_t& last() const { return last_; }
  int64_t count() const { return count_; }

 private:
  void On(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
  std::optional<wire::StateReader> reader_;  // made for the first state's joint count
  lvi::joint_state_t last_{};
  int64_t count_ = 0;
};

}  // namespace lvi::tools::fault
