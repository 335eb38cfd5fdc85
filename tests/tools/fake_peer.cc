// lvi_fake_peer: a stand-in plant or controller for testing tools/launch.sh, the logger and
// lcm-spy without the real ones. Test use only; run it inside a network namespace.
//
//   --role plant       publishes joint_state_t (seq 0, 1, ...) at --rate Hz until SIGTERM
//   --role controller  answers each new state with joint_command_t + control_status_t and
//                      exits 0 after --ticks commands (or with status 3 at --fail-at)
// --key-file FILE signs every message (as the real processes do); --insecure or neither leaves
// the MAC zero. Unknown flags (--mode, --scenario, --scheme, ...) are accepted and ignored.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "common/cli/run_main.h"
#include "common/clock/clock.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_publish.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

int64_t WallUs() { return lvi::clock::WallUs(); }

// Publishes msg signed with auth (MAC zero without a key).
template <class Msg>
int PublishSigned(lcm::LCM& lcm, const lvi::wire::Authenticator& auth, const std::string& ch,
                  const Msg& msg) {
  std::vector<uint8_t> buf;
  return lvi::wire::PublishSigned(lcm, auth, ch, msg, buf);
}

struct Controller {
  lcm::LCM* lcm = nullptr;
  const lvi::wire::Authenticator* auth = nullptr;
  int64_t ticks = 0, fail_at = -1, sent = 0, last_state = -1, publish_errors = 0;
  double ee_error = 1e-5;
  bool failed = false;
  void OnState(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* s) {
    if (s->seq == last_state || sent >= ticks) return;
    last_state = s->seq;
    if (sent == fail_at) {
      failed = true;
      return;
    }
    lvi::joint_command_t c{};
    c.utime = 1000 * sent;
    c.seq = sent;
    c.state_seq = s->seq;
    c.session_id = 4242;
    c.plant_session_id = s->plant_session_id;
    c.num_joints = s->num_joints;
    c.tau.assign(static_cast<size_t>(s->num_joints), 1.0);
    c.publish_wall_utime = WallUs();
    if (PublishSigned(*lcm, *auth, lvi::kCommandChannel, c) != 0) ++publish_errors;
    lvi::control_status_t st{};
    st.utime = c.utime;
    st.command_seq = c.seq;
    st.state_seq = s->seq;
    st.session_id = c.session_id;
    st.scheme = "fake";
    st.solver_status = "solved";
    st.iterations = 5;
    st.kkt_residual = 1e-12;
    st.solve_us = 10.0;
    st.tick_us = 20.0;
    st.ee_error = ee_error;
    st.num_joints = s->num_joints;
    st.x.assign(static_cast<size_t>(s->num_joints), 0.0);
    st.qdd = st.x;
    if (PublishSigned(*lcm, *auth, lvi::kStatusChannel, st) != 0) ++publish_errors;
    ++sent;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string role, url, key_file;
  bool insecure = false;
  double rate = 1000.0, ee_error = 1e-5;
  int64_t ticks = 100, fail_at = -1;
  CLI::App app{"lvi_fake_peer: stand-in plant/controller for script tests", "lvi_fake_peer"};
  app.allow_extras();
  app.add_option("--role", role)->required()->check(CLI::IsMember({"plant", "controller"}));
  app.add_option("--lcm-url", url);
  app.add_option("--rate", rate);
  app.add_option("--ticks", ticks)->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--fail-at", fail_at);
  app.add_option("--ee-error", ee_error);
  app.add_option("--key-file", key_file);
  app.add_flag("--insecure", insecure);
  return lvi::cli::RunMain(app, argc, argv, [&] {
    lvi::wire::Authenticator auth;
    if (!key_file.empty()) auth = lvi::wire::Authenticator(lvi::wire::LoadKeyFile(key_file));
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    lcm::LCM lcm(url);
    if (!lcm.good()) {
      std::cerr << "lvi_fake_peer: cannot open LCM '" << url << "'\n";
      return 2;
    }
    if (role == "plant") {
      const auto period_ns = static_cast<int64_t>(1e9 / rate);
      int64_t next = lvi::clock::MonotonicNs();
      for (int64_t k = 0; g_stop == 0; ++k) {
        lvi::joint_state_t s{};
        s.utime = static_cast<int64_t>(1e6 * static_cast<double>(k) / rate);
        s.seq = k;
        s.num_joints = 6;
        s.q = {0.0, 0.785, -2.6, 0.0, 0.0, 0.0};
        s.qd.assign(6, 0.0);
        s.tau.assign(6, 0.0);
        s.mode = lvi::joint_state_t::MODE_RUNNING;
        s.last_command_seq = k - 1;
        s.publish_wall_utime = WallUs();
        s.plant_session_id = 77;
        PublishSigned(lcm, auth, lvi::kStateChannel, s);
        while (lcm.handleTimeout(0) > 0) {
        }
        next += period_ns;
        lvi::clock::SleepUntilNs(next, [] { return g_stop != 0; });
      }
      std::printf("lvi_fake_peer plant: stopped\n");
      return 0;
    }
    Controller c;
    c.lcm = &lcm;
    c.auth = &auth;
    c.ticks = ticks;
    c.fail_at = fail_at;
    c.ee_error = ee_error;
    lcm.subscribe(lvi::kStateChannel, &Controller::OnState, &c);
    while (g_stop == 0 && c.sent < c.ticks && !c.failed) lcm.handleTimeout(100);
    if (c.failed) {
      std::fprintf(stderr, "lvi_fake_peer controller: failing at tick %lld as asked\n",
                   static_cast<long long>(fail_at));
      return 3;
    }
    std::printf("lvi_fake_peer controller: sent %lld commands, %lld publish errors\n",
                static_cast<long long>(c.sent), static_cast<long long>(c.publish_errors));
    return g_stop ? 1 : 0;
  });
}
