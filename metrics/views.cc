#include "metrics/views.h"

namespace lvi::tools {

StateView ViewOf(const lvi::joint_state_t& m) noexcept {
  StateView v;
  v.utime = m.utime;
  v.seq = m.seq;
  v.publish_wall_utime = m.publish_wall_utime;
  v.mode = m.mode;
  v.flags = m.flags;
  v.n = m.num_joints;
  v.q = m.q.data();
  v.qd = m.qd.data();
  v.tau = m.tau.data();
  return v;
}

CommandView ViewOf(const lvi::joint_command_t& m) noexcept {
  CommandView v;
  v.utime = m.utime;
  v.seq = m.seq;
  v.state_seq = m.state_seq;
  v.session_id = m.session_id;
  v.publish_wall_utime = m.publish_wall_utime;
  v.n = m.num_joints;
  v.tau = m.tau.data();
  return v;
}

StatusView ViewOf(const lvi::control_status_t& m) noexcept {
  StatusView v;
  v.utime = m.utime;
  v.command_seq = m.command_seq;
  v.state_seq = m.state_seq;
  v.session_id = m.session_id;
  v.scheme = m.scheme;
  v.solver_status = m.solver_status;
  v.iterations = m.iterations;
  v.kkt_residual = m.kkt_residual;
  v.solve_us = m.solve_us;
  v.tick_us = m.tick_us;
  v.fallback = m.fallback != 0;
  v.ee_error = m.ee_error;
  v.deadline_misses = m.deadline_misses;
  v.rejected_states = m.rejected_states;
  return v;
}

}  // namespace lvi::tools
