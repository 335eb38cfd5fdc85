// lvi_fault analyze --log FILE [--urdf FILE]
//   Reads an event log written by lvi_logger and prints fault figures as JSON: sessions with
//   their first/last reference and first measured EE position from the statuses, watchdog
//   transitions, takeover torque jumps, limit margins, plant-silence reaction.
//
// Every message on the three lvi channels is read through lvi/wire_view.h's readers (with
// --key-file only authenticated messages count: the processes dropped the others). A message
// the readers refuse for its MAC is counted in "unauthenticated", for a NaN/Inf silently
// skipped, for anything else (layout, joint count, decode, names) counted in "decode_errors".
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/paths/paths.h"
#include "model/arm_model.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

using json = nlohmann::json;

struct AnalyzeOptions {
  std::string log;
  std::string urdf = lvi::paths::DefaultUrdf();
};

struct Session {
  int64_t commands = 0, first_seq = -1, last_seq = -1;
  double first_recv = 0, last_recv = 0;
  double max_tau_step = 0;  // max over ticks of max_j |tau_k - tau_{k-1}|, N*m
  double max_tau_step_first_100 = 0;
  std::vector<double> prev_tau;
};

struct StatusSeen {  // per session, from its control_status_t messages
  std::vector<double> first_ref, last_ref, first_pos;
  int64_t first_state_seq = -1;  // the state its first status answered
};

std::vector<double> Vec(const double* p, int n) { return std::vector<double>(p, p + n); }

class Analyzer {
 public:
  Analyzer(const model::Model& m, const CommonOptions& c)
      : m_(m), c_(c), state_(m.nq), command_(m.nq), status_(m.nq) {}

  void OnEvent(const lcm::LogEvent& ev) {
    if (t_first_ < 0) t_first_ = ev.timestamp;
    const double tr = static_cast<double>(ev.timestamp - t_first_) * 1e-6;
    if (ev.channel == c_.state_ch) {
      if (Accept(state_.Read(Auth(), ev.channel, ev.data, ev.datalen))) OnState(state_.view(), tr);
    } else if (ev.channel == c_.cmd_ch) {
      if (Accept(command_.Read(Auth(), ev.channel, ev.data, ev.datalen))) OnCommand(command_.view(), tr);
    } else if (ev.channel == c_.status_ch) {
      if (Accept(status_.Read(Auth(), ev.channel, ev.data, ev.datalen))) OnStatus(status_.view());
    }
  }

  json Result() const {
    json out;
    out["sessions"] = SessionsJson();
    out["states"] = states_;
    out["decode_errors"] = decode_errors_;
    out["unauthenticated"] = unauthenticated_;
    out["states_by_active_session"] = CountsJson(active_sessions_);
    out["states_by_mode"] = CountsJson(modes_);
    out["safe_transitions"] = transitions_;
    out["takeovers"] = takeovers_;
    out["position_limit_max_excess_rad"] = max_excess_;
    out["position_limit_min_margin_rad"] = min_margin_;
    out["max_abs_qd_over_limit"] = max_abs_qd_ratio_;
    out["last_state_recv_s"] = last_state_recv_;
    out["last_command_recv_s"] = last_cmd_recv_;
    out["commands_after_last_state_ms"] = (last_cmd_recv_ - last_state_recv_) * 1e3;
    out["ee_error_max_m"] = ee_max_;
    out["ee_error_last_m"] = last_ee_;
    out["ee_position_last_m"] = last_ee_pos_;
    return out;
  }

 private:
  bool Accept(wire::ViewCheck check) {
    if (check == wire::ViewCheck::kOk) return true;
    if (wire::IsAuthFailure(check)) {
      ++unauthenticated_;
    } else if (check != wire::ViewCheck::kNonFinite) {
      ++decode_errors_;
    }
    return false;
  }

  void OnState(const wire::JointStateView& s, double tr) {
    ++states_;
    last_state_recv_ = tr;
    ++active_sessions_[s.active_session_id];
    ++modes_[s.mode];
    LimitMargins(s);
    Watchdog(s, tr);
    last_state_tau_ = Vec(s.tau_nm, s.num_joints);
  }

  void LimitMargins(const wire::JointStateView& s) {
    for (int i = 0; i < m_.nq; ++i) {
      const double q = s.q_rad[i];
      max_excess_ = std::max({max_excess_, m_.q_min[i] - q, q - m_.q_max[i]});
      min_margin_ = std::min({min_margin_, q - m_.q_min[i], m_.q_max[i] - q});
      max_abs_qd_ratio_ = std::max(max_abs_qd_ratio_, std::abs(s.qd_rad_s[i]) / m_.qd_max[i]);
    }
  }

  // Plant time of the last state whose last_command_seq changed, and RUNNING -> SAFE transitions.
  void Watchdog(const wire::JointStateView& s, double tr) {
    if (s.last_command_seq != prev_last_cmd_ || s.active_session_id != prev_active_) {
      if (s.mode == lvi::joint_state_t::MODE_RUNNING) last_apply_utime_ = s.utime_us;
    }
    if (prev_mode_ == lvi::joint_state_t::MODE_RUNNING && s.mode == lvi::joint_state_t::MODE_SAFE) {
      transitions_.push_back(
          {{"plant_time_s", static_cast<double>(s.utime_us) * 1e-6},
           {"recv_time_s", tr},
           {"since_last_applied_command_ms", static_cast<double>(s.utime_us - last_apply_utime_) * 1e-3},
           {"since_last_command_received_ms", (tr - last_cmd_recv_) * 1e3}});
    }
    prev_last_cmd_ = s.last_command_seq;
    prev_active_ = s.active_session_id;
    prev_mode_ = s.mode;
  }

  void OnCommand(const wire::JointCommandView& c, double tr) {
    if ((c.flags & wire::kCommandFlagHello) != 0) return;  // an announcement: no torque (docs/SECURITY.md)
    last_cmd_recv_ = tr;
    auto it = sessions_.find(c.session_id);
    if (it == sessions_.end()) it = NewSession(c, tr);
    Session& S = it->second;
    if (!S.prev_tau.empty()) {
      double step = 0;
      for (int i = 0; i < m_.nq; ++i) step = std::max(step, std::abs(c.tau_nm[i] - S.prev_tau[static_cast<std::size_t>(i)]));
      S.max_tau_step = std::max(S.max_tau_step, step);
      if (S.commands < 100) S.max_tau_step_first_100 = std::max(S.max_tau_step_first_100, step);
    }
    S.prev_tau = Vec(c.tau_nm, c.num_joints);
    ++S.commands;
    S.last_seq = c.seq;
    S.last_recv = tr;
  }

  // A session's first command; from the second session on, its torque jump over the applied one.
  std::map<int64_t, Session>::iterator NewSession(const wire::JointCommandView& c, double tr) {
    auto it = sessions_.emplace(c.session_id, Session{}).first;
    session_order_.push_back(c.session_id);
    it->second.first_recv = tr;
    it->second.first_seq = c.seq;
    if (session_order_.size() > 1 && !last_state_tau_.empty()) {
      double jump = 0;
      json per;
      for (int i = 0; i < m_.nq; ++i) {
        const double d = c.tau_nm[i] - last_state_tau_[static_cast<std::size_t>(i)];
        per.push_back(d);
        jump = std::max(jump, std::abs(d));
      }
      takeovers_.push_back({{"session_id", c.session_id}, {"recv_time_s", tr},
                            {"first_tau_minus_applied_tau_nm", per}, {"max_abs_jump_nm", jump}});
    }
    return it;
  }

  void OnStatus(const wire::ControlStatusView& st) {
    ee_max_ = std::max(ee_max_, st.ee_error_m);
    double& by_session = ee_max_by_session_[st.session_id];
    by_session = std::max(by_session, st.ee_error_m);
    last_ee_ = st.ee_error_m;
    last_ee_pos_ = Vec(st.ee_position_m, 3);
    StatusSeen& seen = status_by_session_[st.session_id];
    seen.last_ref = Vec(st.ee_reference_m, 3);
    if (seen.first_ref.empty()) {
      seen.first_ref = seen.last_ref;
      seen.first_pos = last_ee_pos_;
      seen.first_state_seq = st.state_seq;
    }
  }

  json SessionsJson() const {
    json js = json::array();
    for (int64_t id : session_order_) {
      const Session& S = sessions_.at(id);
      const auto ee = ee_max_by_session_.find(id);
      js.push_back({{"session_id", id}, {"commands", S.commands}, {"first_seq", S.first_seq},
                    {"last_seq", S.last_seq}, {"first_recv_s", S.first_recv},
                    {"last_recv_s", S.last_recv}, {"max_tau_step_nm", S.max_tau_step},
                    {"max_tau_step_first_100_nm", S.max_tau_step_first_100},
                    {"ee_error_max_m", ee != ee_max_by_session_.end() ? ee->second : 0.0}});
      const auto seen = status_by_session_.find(id);
      if (seen != status_by_session_.end()) {
        js.back()["first_ee_reference_m"] = seen->second.first_ref;
        js.back()["last_ee_reference_m"] = seen->second.last_ref;
        js.back()["first_ee_position_m"] = seen->second.first_pos;
        js.back()["first_state_seq"] = seen->second.first_state_seq;
      }
    }
    return js;
  }

  template <class K>
  static json CountsJson(const std::map<K, int64_t>& counts) {
    json j = json::object();
    for (const auto& [k, n] : counts) j[std::to_string(k)] = n;
    return j;
  }

  const model::Model& m_;
  const CommonOptions& c_;
  wire::StateReader state_;
  wire::CommandReader command_;
  wire::StatusReader status_;
  int64_t t_first_ = -1;
  int64_t states_ = 0, decode_errors_ = 0, unauthenticated_ = 0;
  double last_state_recv_ = 0, last_cmd_recv_ = 0;
  std::map<int64_t, Session> sessions_;
  std::vector<int64_t> session_order_;
  std::map<int64_t, int64_t> active_sessions_;  // active_session_id -> states
  std::map<int32_t, int64_t> modes_;
  int64_t last_apply_utime_ = -1, prev_last_cmd_ = -2, prev_active_ = 0;
  int32_t prev_mode_ = -1;
  json transitions_ = json::array();
  json takeovers_ = json::array();
  std::vector<double> last_state_tau_;
  double max_excess_ = 0, min_margin_ = std::numeric_limits<double>::infinity();
  double max_abs_qd_ratio_ = 0;
  double ee_max_ = 0, last_ee_ = 0;
  std::vector<double> last_ee_pos_;
  std::map<int64_t, double> ee_max_by_session_;
  std::map<int64_t, StatusSeen> status_by_session_;
};

int RunAnalyze(const CommonOptions& c, const AnalyzeOptions& o) {
  const model::Model m = model::LoadUrdfFile(o.urdf);
  lcm::LogFile log(o.log, "r");
  if (!log.good()) throw std::runtime_error("--log: cannot read \"" + o.log + "\"");
  Analyzer a(m, c);
  while (const lcm::LogEvent* ev = log.readNextEvent()) a.OnEvent(*ev);
  std::cout << a.Result().dump() << std::endl;
  return 0;
}

}  // namespace

Subcommand AddAnalyze(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* s = app.add_subcommand("analyze", "fault figures from an lvi_logger event log");
  AddCommonOptions(s, c, false);
  s->add_option("--log", o->log, "events.lcmlog")->required();
  s->add_option("--urdf", o->urdf, "URDF with the limits")->capture_default_str();
  return {s, [&c, o] { return RunAnalyze(c, *o); }};
}

}  // namespace lvi::tools::fault
