#include "metrics/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/transport/loop_timing_json.h"

namespace lvi::tools {
namespace {

// Messages missing between seq `prev` and a later seq `next` (> prev): next - prev - 1,
// computed without overflow for any int64 pair and capped at INT64_MAX.
int64_t SeqGap(int64_t prev, int64_t next) {
  const uint64_t d = static_cast<uint64_t>(next) - static_cast<uint64_t>(prev) - 1u;
  return d > static_cast<uint64_t>(INT64_MAX) ? INT64_MAX : static_cast<int64_t>(d);
}

// acc += v, saturating at INT64_MAX (v >= 0).
void AddSaturating(int64_t& acc, int64_t v) { acc = v > INT64_MAX - acc ? INT64_MAX : acc + v; }

}  // namespace

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json NumberOrNull(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

// p50/p90/p99/p999 (bucket estimates) and max (exact); nulls when there is no sample.
nlohmann::json PercentilesJson(const stats::HistogramSummary& p) {
  if (p.count == 0) {
    return {{"p50", nullptr}, {"p90", nullptr}, {"p99", nullptr}, {"p999", nullptr}, {"max", nullptr}};
  }
  return {{"p50", p.p50}, {"p90", p.p90}, {"p99", p.p99}, {"p999", p.p999}, {"max", p.max}};
}
nlohmann::json PercentilesJson(const stats::Histogram& h) { return PercentilesJson(h.Summarize()); }

void WriteDouble(std::ostream& os, double v) {
  if (std::isfinite(v)) os << v;  // NaN / Inf -> empty field
}

}  // namespace

const char* ToString(Channel c) {
  switch (c) {
    case Channel::kState: return "state";
    case Channel::kCommand: return "command";
    case Channel::kStatus: return "status";
  }
  return "unknown";
}

const char* ToString(RejectReason r) {
  switch (r) {
    case RejectReason::kDecode: return "decode";
    case RejectReason::kSize: return "size";
    case RejectReason::kNonFinite: return "non_finite";
  }
  return "unknown";
}

void CheckLimits(const Limits& l) {
  const std::size_t n = l.q_min.size();
  if (n == 0) throw std::invalid_argument("limits: expected at least 1 joint, got 0");
  auto check_size = [n](const std::vector<double>& v, const char* name) {
    if (v.size() != n) {
      throw std::invalid_argument(std::string("limits: expected ") + std::to_string(n) + " " +
                                  name + " values, got " + std::to_string(v.size()));
    }
  };
  if (!l.prismatic.empty() && l.prismatic.size() != n) {
    throw std::invalid_argument("limits: expected " + std::to_string(n) +
                                " prismatic flags or none, got " + std::to_string(l.prismatic.size()));
  }
  check_size(l.q_max, "q_max");
  check_size(l.qd_max, "qd_max");
  check_size(l.qdd_max, "qdd_max");
  check_size(l.tau_max, "tau_max");
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(l.q_min[i]) || std::isnan(l.q_max[i]) || !(l.q_min[i] <= l.q_max[i])) {
      throw std::invalid_argument("limits: expected q_min <= q_max for joint " +
                                  std::to_string(i));
    }
    for (auto* v : {&l.qd_max, &l.qdd_max, &l.tau_max}) {
      if (!((*v)[i] >= 0.0)) {
        throw std::invalid_argument("limits: expected non-negative rate/torque limits for joint " +
                                    std::to_string(i) + ", got " + std::to_string((*v)[i]));
      }
    }
  }
}

void WriteCsvHeader(std::ostream& os, int n, const std::vector<bool>& prismatic) {
  if (!prismatic.empty() && prismatic.size() != static_cast<std::size_t>(n)) {
    throw std::invalid_argument("CSV header: expected " + std::to_string(n) +
                                " prismatic flags or none, got " + std::to_string(prismatic.size()));
  }
  os << "t_s,controller_t_s,command_seq,state_seq,period_us,latency_us,compute_us,solve_us,"
        "iterations,solver_status,kkt_residual,fallback,ee_error_m,deadline_misses";
  const char* groups[] = {"q", "qd", "qdd", "tau_cmd"};
  const char* revolute[] = {"rad", "rad_s", "rad_s2", "nm"};
  const char* linear[] = {"m", "m_s", "m_s2", "n"};
  for (int g = 0; g < 4; ++g) {
    for (int i = 0; i < n; ++i) {
      const bool p = !prismatic.empty() && prismatic[static_cast<std::size_t>(i)];
      os << ',' << groups[g] << i << '_' << (p ? linear[g] : revolute[g]);
    }
  }
  os << ",ref_x_m,ref_y_m,ref_z_m\n";
}

void WriteCsvRow(std::ostream& os, const TickRow& r) {
  const auto flags = os.flags();
  const auto prec = os.precision();
  os << std::setprecision(9);
  WriteDouble(os, r.t_s);
  os << ',';
  WriteDouble(os, r.controller_t_s);
  os << ',';
  if (r.command_seq >= 0) os << r.command_seq;
  os << ',';
  if (r.state_seq >= 0) os << r.state_seq;
  for (double v : {r.period_us, r.latency_us, r.compute_us, r.solve_us}) {
    os << ',';
    WriteDouble(os, v);
  }
  os << ',';
  if (r.iterations >= 0) os << r.iterations;
  os << ',' << r.solver_status << ',';
  WriteDouble(os, r.kkt_residual);
  os << ',';
  if (r.fallback >= 0) os << r.fallback;
  os << ',';
  WriteDouble(os, r.ee_error_m);
  os << ',';
  if (r.deadline_misses >= 0) os << r.deadline_misses;
  for (const auto* v : {&r.q, &r.qd, &r.qdd, &r.tau_cmd}) {
    for (double x : *v) {
      os << ',';
      WriteDouble(os, x);
    }
  }
  for (double x : r.ref_m) {
    os << ',';
    WriteDouble(os, x);
  }
  os << '\n';
  os.flags(flags);
  os.precision(prec);
}

RunMetrics::RunMetrics(Limits limits, MetricsSettings settings)
    : limits_(std::move(limits)), settings_(settings) {
  CheckLimits(limits_);
  n_ = limits_.size();
  ring_.resize(kRing);
  for (auto& slot : ring_) {
    slot.q.assign(n_, kNaN);
    slot.qd.assign(n_, kNaN);
    slot.qdd.assign(n_, kNaN);
  }
  last_qd_.assign(n_, 0.0);
  qdd_scratch_.assign(n_, kNaN);
  max_abs_tau_.assign(n_, 0.0);
  for (auto& v : viol_) v.joints.assign(n_, JointViolation{});
  if (settings_.rate_hz > 0.0 && std::isfinite(settings_.rate_hz)) online_nominal_us_ = 1e6 / settings_.rate_hz;
  row_.q.assign(n_, kNaN);
  row_.qd.assign(n_, kNaN);
  row_.qdd.assign(n_, kNaN);
  row_.tau_cmd.assign(n_, kNaN);
  row_.solver_status.reserve(32);
}

const RunMetrics::StateSlot* RunMetrics::FindState(int64_t seq) const {
  if (seq < 0) return nullptr;
  const StateSlot& slot = ring_[static_cast<std::size_t>(seq % kRing)];
  return slot.seq == seq ? &slot : nullptr;
}

double RunMetrics::TimeOfState(int64_t state_seq) const {
  if (const StateSlot* s = FindState(state_seq)) return static_cast<double>(s->utime) * 1e-6;
  return last_state_t_s_;
}

void RunMetrics::Diverge(double t, const std::string& reason) {
  if (diverged_) return;
  diverged_ = true;
  divergence_time_s_ = t;
  divergence_reason_ = reason;
}

void RunMetrics::Violate(Kind kind, int i, double excess, double t) {
  JointViolation& j = viol_[kind].joints[static_cast<std::size_t>(i)];
  if (j.count == 0) j.first_time_s = t;
  ++j.count;
  j.worst_excess = std::max(j.worst_excess, excess);
}

bool RunMetrics::OnState(const StateView& s, int64_t /*recv_utime*/) {
  ++states_received_;
  const double t = static_cast<double>(s.utime_us) * 1e-6;

  if (have_state_ && s.plant_session_id != plant_run_) {
    if (!IsNewRun(s)) {
      ++states_replayed_;  // a recording of a run already seen, or older than this one
      return false;
    }
    ++plant_restarts_;  // a new plant run: sequence and FD history start again
    RememberRun(plant_run_);
    late_cycles_done_ += late_cycles_run_;  // the plant's counters start again with its run
    watchdog_trips_done_ += watchdog_trips_run_;
    late_cycles_run_ = 0;
    watchdog_trips_run_ = 0;
    have_qd_ = false;
    last_state_seq_ = -1;
    timer_.NewPlantRun();
  } else if (have_state_) {
    if (s.seq == last_state_seq_) {
      // Re-publication (lockstep timeout): same physics step, nothing new to check.
      ++states_republished_;
      return false;
    }
    if (s.seq < last_state_seq_) {
      ++states_reordered_;  // late, or a replay of this run (seq 0 included): never a restart
      return false;
    }
    AddSaturating(states_lost_, SeqGap(last_state_seq_, s.seq));
  } else {
    first_state_utime_ = s.utime_us;
  }
  plant_run_ = s.plant_session_id;
  timer_.OnPlantEcho(s.seq, s.publish_mono_ns, s.prev_sent_mono_ns, s.timed_command_seq,
                     s.command_receive_mono_ns, s.command_apply_mono_ns);
  late_cycles_run_ = std::max(late_cycles_run_, s.late_cycles);
  watchdog_trips_run_ = std::max(watchdog_trips_run_, s.watchdog_trips);
  if (s.publish_wall_utime_us > newest_state_wall_) newest_state_wall_ = s.publish_wall_utime_us;

  // Finite-difference acceleration over plant time (see header).
  const double dt = static_cast<double>(s.utime_us - last_state_utime_) * 1e-6;
  const bool fd = have_qd_ && dt > 0.0;
  for (int i = 0; i < n_; ++i) {
    qdd_scratch_[static_cast<std::size_t>(i)] = fd ? (s.qd_rad_s[i] - last_qd_[static_cast<std::size_t>(i)]) / dt : kNaN;
  }

  const double tol = settings_.limit_tolerance;
  bool any[3] = {false, false, false};
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (s.q_rad[i] > limits_.q_max[k] + tol) {
      Violate(kPosition, i, s.q_rad[i] - limits_.q_max[k], t);
      any[kPosition] = true;
    } else if (s.q_rad[i] < limits_.q_min[k] - tol) {
      Violate(kPosition, i, limits_.q_min[k] - s.q_rad[i], t);
      any[kPosition] = true;
    }
    const double aqd = std::abs(s.qd_rad_s[i]);
    if (aqd > limits_.qd_max[k] + tol) {
      Violate(kVelocity, i, aqd - limits_.qd_max[k], t);
      any[kVelocity] = true;
    }
    if (aqd > settings_.divergence_velocity_factor * limits_.qd_max[k]) {
      Diverge(t, "velocity of joint " + std::to_string(i) + " beyond " +
                     std::to_string(settings_.divergence_velocity_factor) + " x qd_max");
    }
    const double aqdd = std::abs(qdd_scratch_[k]);
    if (fd && aqdd > limits_.qdd_max[k] + tol) {
      Violate(kAcceleration, i, aqdd - limits_.qdd_max[k], t);
      any[kAcceleration] = true;
    }
  }
  for (int kind = 0; kind < 3; ++kind) {
    if (any[kind]) ++viol_[kind].ticks;
  }

  StateSlot& slot = ring_[static_cast<std::size_t>(s.seq % kRing)];
  slot.seq = s.seq;
  slot.utime = s.utime_us;
  slot.publish_wall_utime = s.publish_wall_utime_us;
  std::copy(s.q_rad, s.q_rad + n_, slot.q.begin());
  std::copy(s.qd_rad_s, s.qd_rad_s + n_, slot.qd.begin());
  std::copy(qdd_scratch_.begin(), qdd_scratch_.end(), slot.qdd.begin());

  std::copy(s.qd_rad_s, s.qd_rad_s + n_, last_qd_.begin());
  have_qd_ = true;
  have_state_ = true;
  last_state_seq_ = s.seq;
  last_state_utime_ = s.utime_us;
  last_state_t_s_ = t;
  return true;
}

bool RunMetrics::IsNewRun(const StateView& s) const {
  for (int64_t r : old_runs_) {
    if (r != 0 && r == s.plant_session_id) return false;
  }
  // A plant that restarts publishes later than everything of the run before it; a recording of
  // an earlier run (never seen here) carries older wall times. 0 = no wall clock (lvi_sim).
  return s.publish_wall_utime_us <= 0 || s.publish_wall_utime_us > newest_state_wall_;
}

void RunMetrics::RememberRun(int64_t run) {
  old_runs_[static_cast<std::size_t>(old_run_next_)] = run;
  old_run_next_ = (old_run_next_ + 1) % kOldRuns;
}

void RunMetrics::EmitPending() {
  if (!pending_) return;
  pending_ = false;
  if (sink_) sink_(row_);
}

void RunMetrics::OnCommand(const CommandView& c, int64_t /*recv_utime*/) {
  if ((c.flags & wire::kCommandFlagHello) != 0) {
    ++hellos_;  // an announcement (docs/SECURITY.md): no torque, no tick
    return;
  }
  if (have_command_ && c.session_id == session_id_ && c.seq <= last_command_seq_) {
    // A re-sent command (the controller answers a re-published state with its last command)
    // or one out of order: not a new tick, no row, no timing sample.
    ++commands_reordered_;
    return;
  }
  EmitPending();
  ++commands_received_;
  const double t = TimeOfState(c.state_seq);

  double period = kNaN;
  if (!have_command_ || c.session_id != session_id_) {
    // A new controller session: its sequence starts afresh, nothing is lost across it.
    ++sessions_;
    if (!have_command_) first_command_utime_ = c.utime_us;
    session_id_ = c.session_id;
    last_command_seq_ = c.seq;
    last_command_wall_ = c.publish_wall_utime_us;
  } else {
    AddSaturating(commands_lost_, SeqGap(last_command_seq_, c.seq));  // c.seq > last here
    if (c.publish_wall_utime_us > 0 && last_command_wall_ > 0) {
      period = static_cast<double>(c.publish_wall_utime_us - last_command_wall_);
      period_us_.Add(period);
      if (online_nominal_us_ > 0.0) jitter_us_.Add(std::abs(period - online_nominal_us_));
    }
    last_command_seq_ = c.seq;
    last_command_wall_ = c.publish_wall_utime_us;
  }
  have_command_ = true;
  last_command_utime_ = c.utime_us;
  last_controller_t_s_ = static_cast<double>(c.utime_us) * 1e-6;

  double latency = kNaN;
  const StateSlot* st = FindState(c.state_seq);
  if (st && c.publish_wall_utime_us > 0 && st->publish_wall_utime > 0) {
    latency = static_cast<double>(c.publish_wall_utime_us - st->publish_wall_utime);
    latency_us_.Add(latency);
  }

  const double tol = settings_.limit_tolerance;
  bool any = false;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double a = std::abs(c.tau_nm[i]);
    max_abs_tau_[k] = std::max(max_abs_tau_[k], a);
    if (a > limits_.tau_max[k] + tol) {
      Violate(kTorque, i, a - limits_.tau_max[k], t);
      any = true;
    }
    if (a > settings_.divergence_torque_factor * limits_.tau_max[k]) {
      Diverge(t, "commanded torque of joint " + std::to_string(i) + " beyond " +
                     std::to_string(settings_.divergence_torque_factor) + " x tau_max");
    }
  }
  if (any) ++viol_[kTorque].ticks;

  row_.t_s = t;
  row_.controller_t_s = static_cast<double>(c.utime_us) * 1e-6;
  row_.command_seq = c.seq;
  row_.state_seq = c.state_seq;
  row_.period_us = period;
  row_.latency_us = latency;
  row_.compute_us = kNaN;
  row_.solve_us = kNaN;
  row_.iterations = -1;
  row_.solver_status.clear();
  row_.kkt_residual = kNaN;
  row_.fallback = -1;
  row_.ee_error_m = kNaN;
  for (double& x : row_.ref_m) x = kNaN;
  row_.deadline_misses = -1;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    row_.q[k] = st ? st->q[k] : kNaN;
    row_.qd[k] = st ? st->qd[k] : kNaN;
    row_.qdd[k] = st ? st->qdd[k] : kNaN;
    row_.tau_cmd[k] = c.tau_nm[i];
  }
  pending_ = true;
}

void RunMetrics::OnTargetStatus(const StatusView& s, double t) {
  if (s.target_seq < 0) return;
  if (s.target_seq != target_seq_) {
    target_seq_ = s.target_seq;
    target_state_ = 1;
    target_start_t_ = t;
    ++targets_seen_;
  }
  if (s.target_state == target_state_) return;
  if (s.target_state == 2) {
    const double dt = t - target_start_t_;
    if (targets_reached_ < static_cast<int64_t>(reach_s_.size())) {
      reach_s_[static_cast<size_t>(targets_reached_)] = dt;
    }
    ++targets_reached_;
    max_reach_s_ = std::max(max_reach_s_, dt);
  } else if (s.target_state == 3) {
    ++targets_given_up_;
  }
  target_state_ = s.target_state;
}

void RunMetrics::OnStatus(const StatusView& s, int64_t /*recv_utime*/) {
  ++statuses_received_;
  const double t = TimeOfState(s.state_seq);
  if (!have_status_ || s.session_id != status_session_id_) {
    status_session_id_ = s.session_id;
    last_status_command_seq_ = s.command_seq;
  } else if (s.command_seq > last_status_command_seq_) {
    AddSaturating(statuses_lost_, SeqGap(last_status_command_seq_, s.command_seq));
    last_status_command_seq_ = s.command_seq;
  } else {
    ++statuses_repeated_;  // the status of a re-sent command: already counted
    return;
  }
  have_status_ = true;

  transport::ChainStamps c;
  c.state_step_done = s.state_step_done_mono_ns;
  c.state_publish = s.state_publish_mono_ns;
  c.arrival = s.state_arrival_mono_ns;
  c.decoded = s.state_decoded_mono_ns;
  c.tick_start = s.tick_start_mono_ns;
  c.step_done = s.step_done_mono_ns;
  c.command_signed = s.command_signed_mono_ns;
  c.command_sent = s.command_sent_mono_ns;
  timer_.OnTick(s.command_seq, c);
  compute_us_.Add(s.tick_us);
  solve_us_.Add(s.solve_us);
  iterations_.Add(static_cast<double>(s.iterations));
  auto it = status_counts_.find(s.solver_status);
  if (it != status_counts_.end()) {
    ++it->second;
  } else if (status_counts_.size() < kMaxSolverStatusNames) {
    status_counts_.emplace(std::string(s.solver_status), 1);
  } else {
    ++status_counts_["(other)"];  // forged names cannot grow the map without bound
  }
  if (scheme_seen_.empty() && !s.scheme.empty()) scheme_seen_ = std::string(s.scheme);
  if (std::isfinite(s.kkt_residual)) {
    kkt_max_ = have_kkt_ ? std::max(kkt_max_, s.kkt_residual) : s.kkt_residual;
    have_kkt_ = true;
  }
  if (s.fallback) ++fallback_ticks_;
  OnTargetStatus(s, t);
  ee_error_max_ = std::max(ee_error_max_, s.ee_error_m);
  ee_error_sq_sum_ += s.ee_error_m * s.ee_error_m;
  ++ee_error_count_;
  deadline_misses_ = std::max(deadline_misses_, s.deadline_misses);
  plant_missing_events_ = std::max(plant_missing_events_, s.plant_missing_events);
  controller_rejected_states_ = std::max(controller_rejected_states_, s.rejected_states);
  if (s.ee_error_m > settings_.divergence_ee_error_m) {
    Diverge(t, "end-effector error beyond " + std::to_string(settings_.divergence_ee_error_m) +
                   " m");
  }

  if (pending_ && row_.command_seq == s.command_seq) {
    row_.compute_us = s.tick_us;
    row_.solve_us = s.solve_us;
    row_.iterations = s.iterations;
    row_.solver_status.assign(s.solver_status.data(), s.solver_status.size());
    row_.kkt_residual = s.kkt_residual;
    row_.fallback = s.fallback ? 1 : 0;
    row_.ee_error_m = s.ee_error_m;
    for (int k = 0; k < 3; ++k) row_.ref_m[k] = s.ee_reference_m ? s.ee_reference_m[k] : kNaN;
    row_.deadline_misses = s.deadline_misses;
    EmitPending();
  }
}

void RunMetrics::OnRejected(Channel channel, RejectReason reason) {
  ++rejected_[static_cast<int>(channel)];
  ++rejected_reason_[static_cast<int>(channel)][static_cast<int>(reason)];
  if (channel == Channel::kState && reason == RejectReason::kNonFinite) {
    Diverge(last_state_t_s_, "state with non-finite values");
  }
}

void RunMetrics::Finish() { EmitPending(); }

double RunMetrics::ee_error_rms_m() const {
  if (ee_error_count_ == 0) return 0.0;
  return std::sqrt(ee_error_sq_sum_ / static_cast<double>(ee_error_count_));
}

double RunMetrics::duration_s() const {
  if (have_state_) return static_cast<double>(last_state_utime_ - first_state_utime_) * 1e-6;
  if (have_command_) return static_cast<double>(last_command_utime_ - first_command_utime_) * 1e-6;
  return 0.0;
}

nlohmann::json RunMetrics::Summary(const RunInfo& info) const {
  using nlohmann::json;
  json j;
  j["scenario"] = info.scenario;
  j["scheme"] = info.scheme.empty() ? scheme_seen_ : info.scheme;
  j["mode"] = info.mode;
  j["rate_hz"] = info.rate_hz;
  j["duration_s"] = duration_s();
  j["ticks"] = commands_received_;
  j["completed"] = info.completed;
  j["ee_error_max_m"] = ee_error_max_;
  j["ee_error_rms_m"] = ee_error_rms_m();
  const char* kinds[] = {"position", "velocity", "acceleration", "torque"};
  json lv = json::object();
  json details = json::object();
  for (int k = 0; k < 4; ++k) {
    lv[kinds[k]] = viol_[k].ticks;
    json per_joint = json::array();
    for (const auto& jv : viol_[k].joints) {
      per_joint.push_back({{"count", jv.count},
                           {"worst_excess", jv.worst_excess},
                           {"first_time_s", jv.count > 0 ? json(jv.first_time_s) : json(nullptr)}});
    }
    details[kinds[k]] = per_joint;
  }
  j["limit_violations"] = lv;
  j["max_abs_torque_nm"] = max_abs_tau_;
  j["diverged"] = diverged_;
  j["divergence_time_s"] = diverged_ ? json(divergence_time_s_) : json(nullptr);
  j["deadline_misses"] = deadline_misses_;
  j["plant_late_cycles"] = plant_late_cycles();
  j["plant_watchdog_trips"] = plant_watchdog_trips();
  j["plant_missing_events"] = plant_missing_events();
  j["messages_lost"] = messages_lost();
  j["timing_us"] = {{"period", PercentilesJson(period_us_)},
                    {"latency", PercentilesJson(latency_us_)},
                    {"compute", PercentilesJson(compute_us_)},
                    {"solve", PercentilesJson(solve_us_)}};
  j["hops_us"] = transport::LoopTimingJson(timer_.Summarize());
  json counts = json::object();
  for (const auto& [k, v] : status_counts_) counts[k] = v;
  j["solver_status_counts"] = counts;
  const stats::HistogramSummary it = iterations_.Summarize();
  j["solver_iterations"] = it.count ? json{{"p50", it.p50}, {"max", it.max}}
                                    : json{{"p50", nullptr}, {"max", nullptr}};
  j["kkt_residual_max"] = have_kkt_ ? json(kkt_max_) : json(nullptr);

  // Extras (not part of the fixed key set).
  j["limit_details"] = details;
  j["limit_details"]["tolerance"] = settings_.limit_tolerance;
  j["limit_details"]["acceleration_method"] =
      "finite difference of successive measured qd over plant time";
  j["divergence_reason"] = diverged_ ? json(divergence_reason_) : json(nullptr);
  j["divergence_criteria"] = {{"velocity_factor", settings_.divergence_velocity_factor},
                              {"torque_factor", settings_.divergence_torque_factor},
                              {"ee_error_m", settings_.divergence_ee_error_m}};
  j["period_jitter_us"] = JitterJson(info.rate_hz);
  if (targets_seen_ > 0) {  // [targets] runs: what the statuses said
    json reach = json::array();
    for (int64_t k = 0; k < std::min<int64_t>(targets_reached_, static_cast<int64_t>(reach_s_.size())); ++k) {
      reach.push_back(reach_s_[static_cast<size_t>(k)]);
    }
    j["targets"] = {{"seen", targets_seen_}, {"reached", targets_reached_},
                    {"given_up", targets_given_up_}, {"reach_s", reach}, {"max_reach_s", max_reach_s_}};
  }
  j["messages"] = {
      {"states_received", states_received_},
      {"states_lost", states_lost_},
      {"states_republished", states_republished_},
      {"states_out_of_order", states_reordered_},
      {"plant_restarts", plant_restarts_},
      {"states_replayed", states_replayed_},
      {"commands_received", commands_received_},
      {"commands_lost", commands_lost_},
      {"commands_repeated_or_out_of_order", commands_reordered_},
      {"command_sessions", sessions_},
      {"hellos", hellos_},
      {"statuses_received", statuses_received_},
      {"statuses_lost", statuses_lost_},
      {"statuses_repeated", statuses_repeated_},
      {"fallback_ticks", fallback_ticks_},
      {"controller_rejected_states", controller_rejected_states_},
  };
  json rej = json::object();
  for (int c = 0; c < 3; ++c) {
    rej[ToString(static_cast<Channel>(c))] = {
        {"total", rejected_[c]},
        {"decode", rejected_reason_[c][0]},
        {"size", rejected_reason_[c][1]},
        {"non_finite", rejected_reason_[c][2]}};
  }
  j["rejected"] = rej;
  j["controller_time_s"] = last_controller_t_s_;
  return j;
}

nlohmann::json RunMetrics::JitterJson(double info_rate_hz) const {
  using nlohmann::json;
  double nominal = info_rate_hz > 0.0 && std::isfinite(info_rate_hz) ? 1e6 / info_rate_hz : online_nominal_us_;
  if (nominal <= 0.0 && !period_us_.empty()) nominal = period_us_.Percentile(50.0);  // rate unknown
  json out;
  if (nominal <= 0.0 || period_us_.empty()) {
    out = PercentilesJson(stats::HistogramSummary{});
    out["source"] = nullptr;
  } else if (nominal == online_nominal_us_) {
    out = PercentilesJson(jitter_us_);
    out["source"] = "online";
  } else {
    // The nominal period is known only now: map every period bucket to |bucket - nominal|.
    // Each sample moves by less than its bucket's width (< period / 128). The exact period min
    // and max give the exact jitter max and a lower bound.
    stats::Histogram derived;
    period_us_.ForEachBucket([&](double v, int64_t n) { derived.Add(std::abs(v - nominal), n); });
    stats::HistogramSummary d = derived.Summarize();
    const double pmin = period_us_.min(), pmax = period_us_.max();
    const double jmax = std::max(std::abs(pmax - nominal), std::abs(pmin - nominal));
    const double jmin = nominal < pmin ? pmin - nominal : (nominal > pmax ? nominal - pmax : 0.0);
    for (double* v : {&d.p50, &d.p90, &d.p99, &d.p999}) *v = std::clamp(*v, jmin, jmax);
    d.max = jmax;
    out = PercentilesJson(d);
    out["source"] = "period_buckets";
  }
  out["nominal_period_us"] = NumberOrNull(nominal > 0.0 ? nominal : kNaN);
  return out;
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp, std::ios::trunc);
    if (!os) throw std::runtime_error("cannot write summary '" + tmp + "'");
    // Strings from flags may hold any bytes: replace invalid UTF-8 rather than lose the file.
    os << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    os.flush();
    if (!os) throw std::runtime_error("write failed for summary '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "'");
  }
}

}  // namespace lvi::tools
