// lvi_target: sends targets to a running lvi_controller with a [targets] scenario
// (docs/CONTROLLER.md "Streamed targets"). It learns the controller's session id from its
// control_status_t (verified with the key), publishes a signed task_target_t on LVI_TARGET with
// that session id and a seq that grows with the wall clock (so that every later target of the
// same session is newer), and with --wait follows the status until the controller reports the
// target reached or given up.
// Exit status: 0 sent (with --wait: reached; --from-file: every target reached); 1 no status from
// a controller, given up, rejected (the status never shows the seq) or --timeout passed; 2 bad input.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "common/cli/run_main.h"
#include "lvi/channels.h"
#include "lvi/task_target_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"
#include "lvi/wire_view.h"
#include "sim/targets_file.h"

namespace {

struct Options {
  std::string key_file;
  bool insecure = false;
  std::string lcm_url;
  std::vector<double> position, rotation;
  std::string frame;  // "" = the controller's task frame
  double max_speed = 0.0, max_acceleration = 0.0;
  bool wait = false;
  double timeout = 30.0;
  std::string from_file;
  std::string status_channel = lvi::kStatusChannel;
  std::string target_channel = lvi::kTargetChannel;
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int64_t WallUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch()).count();
}

// The newest verified control status.
class StatusWatch {
 public:
  StatusWatch(lcm::LCM& lcm, const lvi::wire::Authenticator& auth, std::string channel)
      : lcm_(lcm), auth_(auth), channel_(std::move(channel)) {
    lcm_.subscribe(channel_, &StatusWatch::OnRaw, this);
  }
  // Handles messages until `done()` or the absolute steady time `until` (s). True when done.
  template <class Done>
  bool WaitFor(double until, Done done) {
    while (!done()) {
      const double left = until - Now();
      if (left <= 0.0) return false;
      lcm_.handleTimeout(static_cast<int>(std::min(left, 0.1) * 1000.0) + 1);
    }
    return true;
  }
  bool have() const { return have_; }
  const lvi::wire::ControlStatusView& view() const { return reader_->view(); }

 private:
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    const int len = static_cast<int>(rbuf->data_size);
    int32_t n = -1;
    if (auth_.Verify(channel_, rbuf->data, len) != lvi::wire::AuthCheck::kOk) return;
    if (!lvi::ControlStatusLayoutOk(rbuf->data, len, lvi::wire::kMaxNameBytes, &n) || n < 1) return;
    if (!reader_ || reader_->num_joints() != n) reader_ = std::make_unique<lvi::wire::StatusReader>(n);
    if (reader_->Read(auth_, channel_, rbuf->data, len) == lvi::wire::ViewCheck::kOk) have_ = true;
  }
  lcm::LCM& lcm_;
  lvi::wire::Authenticator auth_;
  std::string channel_;
  std::unique_ptr<lvi::wire::StatusReader> reader_;
  bool have_ = false;
};

lvi::task_target_t MessageOf(const Options& o, const lvi::control::Target& g, int64_t session) {
  lvi::task_target_t m{};
  m.utime = WallUs();
  m.seq = g.seq;
  m.session_id = session;
  m.frame = o.frame;
  for (int k = 0; k < 3; ++k) {
    m.position[k] = g.position[k];
    m.rotation[k] = g.rotation[k];
  }
  m.has_rotation = g.has_rotation ? 1 : 0;
  m.max_speed = g.max_speed;
  m.max_acceleration = g.max_acceleration;
  return m;
}

// Publishes one target and, when `wait`, follows the status: 0 reached, 1 given up or timeout.
int SendOne(lcm::LCM& lcm, StatusWatch& watch, const lvi::wire::Authenticator& auth, const Options& o,
            const lvi::control::Target& g, int64_t session, bool wait) {
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(o.target_channel, MessageOf(o, g, session), buf);
  if (len < 0 || lcm.publish(o.target_channel, buf.data(), static_cast<unsigned>(len)) != 0) {
    throw std::runtime_error("cannot publish on " + o.target_channel);
  }
  const double t0 = Now();
  if (!wait) {
    std::printf("{\"seq\": %lld, \"session_id\": %lld, \"state\": \"sent\"}\n",
                static_cast<long long>(g.seq), static_cast<long long>(session));
    return 0;
  }
  const auto settled = [&] {
    const auto& v = watch.view();
    return v.target_seq == g.seq && (v.target_state == 2 || v.target_state == 3);
  };
  const bool done = watch.WaitFor(t0 + o.timeout, settled);
  const auto& v = watch.view();
  const char* state = !done ? "timeout" : (v.target_state == 2 ? "reached" : "given_up");
  std::printf("{\"seq\": %lld, \"session_id\": %lld, \"state\": \"%s\", \"distance_m\": %.6g, "
              "\"wall_s\": %.3f}\n",
              static_cast<long long>(g.seq), static_cast<long long>(session), state,
              v.target_seq == g.seq ? v.target_distance : -1.0, Now() - t0);
  std::fflush(stdout);
  return done && v.target_state == 2 ? 0 : 1;
}

int Run(const Options& o) {
  const lvi::wire::Authenticator auth = lvi::wire::Authenticator::FromOptions(o.key_file, o.insecure);
  std::vector<lvi::tools::TimedTarget> list;
  if (!o.from_file.empty()) {
    if (!o.position.empty()) throw std::invalid_argument("--position and --from-file exclude each other");
    list = lvi::tools::ReadTargetsFile(o.from_file);
    if (list.empty()) throw std::invalid_argument(o.from_file + ": no targets");
    if (!o.rotation.empty()) throw std::invalid_argument("--rotation: not with --from-file");
  } else {
    if (o.position.size() != 3) throw std::invalid_argument("--position: expected X Y Z (m)");
    lvi::tools::TimedTarget t{};
    t.target.position = Eigen::Vector3d(o.position[0], o.position[1], o.position[2]);
    if (!o.rotation.empty()) {
      if (o.rotation.size() != 3) throw std::invalid_argument("--rotation: expected RX RY RZ (rad)");
      t.target.has_rotation = true;
      t.target.rotation = Eigen::Vector3d(o.rotation[0], o.rotation[1], o.rotation[2]);
    }
    t.target.max_speed = o.max_speed;
    t.target.max_acceleration = o.max_acceleration;
    list.push_back(t);
  }
  for (const auto& t : list) {
    if (!t.target.position.allFinite() || !t.target.rotation.allFinite() ||
        !std::isfinite(t.target.max_speed) || !std::isfinite(t.target.max_acceleration)) {
      throw std::invalid_argument("targets must be finite");
    }
    if (t.target.max_speed < 0.0 || t.target.max_acceleration < 0.0) {
      throw std::invalid_argument("--max-speed and --max-acceleration must be >= 0");
    }
  }
  if (!(o.timeout > 0.0) || !std::isfinite(o.timeout)) throw std::invalid_argument("--timeout must be > 0 s");
  if (o.frame.size() > static_cast<size_t>(lvi::wire::kMaxNameBytes)) throw std::invalid_argument("--frame: too long");

  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL '" + o.lcm_url + "'");
  StatusWatch watch(lcm, auth, o.status_channel);
  if (!watch.WaitFor(Now() + o.timeout, [&] { return watch.have(); })) {
    std::fprintf(stderr, "lvi_target: no verified control status on %s within %g s\n",
                 o.status_channel.c_str(), o.timeout);
    return 1;
  }
  const int64_t session = watch.view().session_id;
  // seq: microseconds of wall time, so that a later lvi_target of this session sends newer ones.
  int64_t seq = std::max<int64_t>(WallUs(), watch.view().target_seq + 1);
  const bool wait = o.wait || list.size() > 1;
  for (auto& t : list) {
    t.target.seq = seq++;
    if (SendOne(lcm, watch, auth, o, t.target, session, wait) != 0) return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"lvi_target: sends a target (or a list) to a running lvi_controller with a [targets] "
               "scenario; learns the session id from its status. Exit 0 = sent (--wait: reached), "
               "1 = no controller, given up or timeout, 2 = bad input.", "lvi_target"};
  app.add_option("--key-file", o.key_file, "message-authentication key (lvi_keygen); required unless --insecure")
      ->envname("LVI_KEY_FILE");
  app.add_flag("--insecure", o.insecure, "sign nothing and verify nothing (a controller with a key drops it)");
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else LCM's default)");
  app.add_option("--position", o.position, "target position X Y Z, m, base frame")->expected(3);
  app.add_option("--rotation", o.rotation, "target rotation vector RX RY RZ, rad, base frame (orientation "
                 "and pose tasks; a position task rejects it, reason rotation)")->expected(3);
  app.add_option("--frame", o.frame, "the task frame the target is for (default: the controller's)");
  app.add_option("--max-speed", o.max_speed, "m/s (0 = the scenario's [targets] max_speed)")->capture_default_str();
  app.add_option("--max-acceleration", o.max_acceleration, "m/s^2 (0 = the scenario's)")->capture_default_str();
  app.add_flag("--wait", o.wait, "wait until the controller reports the target reached (exit 0) or given up (1)");
  app.add_option("--timeout", o.timeout, "s to wait for the status and, with --wait, for each target")
      ->capture_default_str();
  app.add_option("--from-file", o.from_file, "send the targets of a list (t_s, x, y, z[, max_speed, "
                 "max_acceleration[, rx, ry, rz]] per line; t_s ignored), each after the last was reached");
  app.add_option("--status-channel", o.status_channel, "control_status_t channel")->capture_default_str();
  app.add_option("--target-channel", o.target_channel, "task_target_t channel")->capture_default_str();
  return lvi::cli::RunMain(app, argc, argv, [&] { return Run(o); });
}
