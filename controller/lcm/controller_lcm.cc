#include "controller/lcm/controller_lcm.h"

#include <cmath>

#include "lvi/wire_view.h"

namespace lvi::control {

const char* ToString(StateCheck check) {
  switch (check) {
    case StateCheck::kAccepted: return "accepted";
    case StateCheck::kRepublished: return "republished";
    case StateCheck::kSize: return "size";
    case StateCheck::kNonFinite: return "non_finite";
    case StateCheck::kDuplicate: return "duplicate";
    case StateCheck::kOutOfOrder: return "out_of_order";
    case StateCheck::kWrongPlant: return "wrong_plant";
    case StateCheck::kWrongChallenge: return "wrong_challenge";
  }
  return "unknown";
}

namespace {

bool Finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

}  // namespace

StateDecoder::StateDecoder(int num_joints, int64_t challenge) : n_(num_joints), challenge_(challenge) {}

void StateDecoder::Reset() {
  last_seq_ = -1;
  plant_session_ = 0;
}

StateCheck StateDecoder::Count(StateCheck result) noexcept {
  last_check_ = result;
  switch (result) {
    case StateCheck::kAccepted: ++counters_.accepted; break;
    case StateCheck::kRepublished: ++counters_.republished; break;
    case StateCheck::kSize: ++counters_.size; ++counters_.rejected; break;
    case StateCheck::kNonFinite: ++counters_.non_finite; ++counters_.rejected; break;
    case StateCheck::kDuplicate: ++counters_.duplicate; ++counters_.rejected; break;
    case StateCheck::kOutOfOrder: ++counters_.out_of_order; ++counters_.rejected; break;
    case StateCheck::kWrongPlant: ++counters_.wrong_plant; ++counters_.rejected; break;
    case StateCheck::kWrongChallenge: ++counters_.wrong_challenge; ++counters_.rejected; break;
  }
  return result;
}

StateCheck StateDecoder::Decode(const lvi::joint_state_t& msg, JointState& out,
                                StateMeta& meta) noexcept {
  const size_t n = static_cast<size_t>(n_);
  if (msg.q.size() != n || msg.qd.size() != n || msg.tau.size() != n) return Count(StateCheck::kSize);
  return Decode(wire::ViewOf(msg), out, meta);
}

StateCheck StateDecoder::Decode(const wire::JointStateView& v, JointState& out,
                                StateMeta& meta) noexcept {
  StateCheck result = StateCheck::kAccepted;
  if (v.num_joints != n_ || v.q_rad == nullptr || v.qd_rad_s == nullptr || v.tau_nm == nullptr) {
    result = StateCheck::kSize;
  } else if (!Finite(v.q_rad, n_) || !Finite(v.qd_rad_s, n_)) {
    result = StateCheck::kNonFinite;
  } else if (challenge_ != 0 && v.challenge != challenge_) {
    result = StateCheck::kWrongChallenge;
  } else if (v.plant_session_id == 0 ||
             (plant_session_ != 0 && v.plant_session_id != plant_session_)) {
    result = StateCheck::kWrongPlant;
  } else if (v.seq < 0 || (last_seq_ >= 0 && v.seq < last_seq_)) {
    result = StateCheck::kOutOfOrder;
  } else if (last_seq_ >= 0 && v.seq == last_seq_) {
    result = (v.flags & lvi::joint_state_t::FLAG_REPUBLISHED) != 0 ? StateCheck::kRepublished
                                                                  : StateCheck::kDuplicate;
  }
  Count(result);
  if (result != StateCheck::kAccepted) return result;

  if (out.q.size() != n_) out.q.resize(n_);  // first call only
  if (out.qd.size() != n_) out.qd.resize(n_);
  for (int i = 0; i < n_; ++i) {
    out.q[i] = v.q_rad[i];
    out.qd[i] = v.qd_rad_s[i];
  }
  out.t = static_cast<double>(v.utime_us) * 1e-6;
  out.seq = v.seq;
  meta.utime = v.utime_us;
  meta.publish_wall_utime = v.publish_wall_utime_us;
  meta.mode = v.mode;
  meta.flags = v.flags;
  meta.last_command_seq = v.last_command_seq;
  meta.active_session_id = v.active_session_id;
  meta.plant_session_id = v.plant_session_id;
  meta.challenge = v.challenge;
  static_cast<wire::StateLoopStamps&>(meta) = v;  // every loop timing stamp, as one struct
  plant_session_ = v.plant_session_id;
  last_seq_ = v.seq;
  return result;
}

void ToLcm(const Command& command, const CommandEnvelope& env, lvi::joint_command_t& msg) noexcept {
  const auto n = static_cast<size_t>(command.tau.size());
  msg.utime = env.utime;
  msg.seq = env.seq;
  msg.state_seq = command.state_seq;
  msg.session_id = env.session_id;
  msg.publish_wall_utime = env.publish_wall_utime;
  msg.plant_session_id = env.plant_session_id;
  msg.flags = 0;
  msg.num_joints = static_cast<int32_t>(n);
  msg.tau.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double v = command.tau[static_cast<Eigen::Index>(i)];
    msg.tau[i] = std::isfinite(v) ? v : 0.0;  // the core never sends NaN; the adapter makes sure
  }
}

void ToLcm(const Command& command, const CommandEnvelope& env, lvi::control_status_t& msg) noexcept {
  const ControlStatus& s = command.status;
  const auto n = static_cast<size_t>(command.tau.size());
  msg.utime = env.utime;
  msg.command_seq = env.seq;
  msg.state_seq = command.state_seq;
  msg.session_id = env.session_id;
  msg.scheme.assign(s.scheme);
  msg.solver_status.assign(s.solver_used ? s.solver_status_name : "none");
  msg.iterations = s.iterations;
  msg.kkt_residual = s.kkt_residual;
  msg.solve_us = s.solve_us;
  msg.tick_us = env.tick_us;
  msg.fallback = s.fallback ? 1 : 0;
  for (int i = 0; i < 3; ++i) {
    msg.ee_position[i] = s.ee_position[i];
    msg.ee_reference[i] = s.ee_reference[i];
  }
  msg.ee_error = s.ee_error;
  msg.deadline_misses = env.deadline_misses;
  msg.plant_missing_events = env.plant_missing_events;
  msg.rejected_states = env.rejected_states;
  msg.unauthenticated_states = env.unauthenticated_states;
  const TickStamps& t = env.stamps;
  msg.state_step_done_mono_ns = t.state_step_done;
  msg.state_publish_mono_ns = t.state_publish;
  msg.state_arrival_mono_ns = t.arrival;
  msg.state_decoded_mono_ns = t.decoded;
  msg.tick_start_mono_ns = t.tick_start;
  msg.step_done_mono_ns = t.step_done;
  msg.command_signed_mono_ns = t.command_signed;
  msg.command_sent_mono_ns = t.command_sent;
  msg.target_seq = command.status.target_seq;
  msg.target_state = static_cast<int8_t>(command.status.target_state);
  msg.target_distance = command.status.target_distance;
  msg.num_joints = static_cast<int32_t>(n);
  msg.x.resize(n);
  msg.qdd.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    msg.x[i] = k < s.x.size() ? s.x[k] : 0.0;
    msg.qdd[i] = k < s.qdd.size() ? s.qdd[k] : 0.0;
  }
}

bool FromLcm(const lvi::joint_command_t& msg, int num_joints, Eigen::VectorXd& tau) noexcept {
  const auto n = static_cast<size_t>(num_joints);
  if (msg.num_joints != num_joints || msg.tau.size() != n || !Finite(msg.tau.data(), num_joints)) return false;
  if (tau.size() != num_joints) tau.resize(num_joints);
  for (int i = 0; i < num_joints; ++i) tau[i] = msg.tau[static_cast<size_t>(i)];
  return true;
}

}  // namespace lvi::control
