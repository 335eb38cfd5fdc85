#pragma once
// Plain views of the three lvi messages, one struct per message type, made by the checked readers
// of lvi/wire_view.h (received bytes) or by lvi::wire::ViewOf (a message of this process). The
// pure cores (plant/command_filter.h, metrics/run_metrics.h) take these and no LCM type.
//
// Field names carry their unit (_us, _rad, _rad_s, _rad_s2, _nm, _m); lcmtypes/*.lcm documents
// each field. A pointer field points at num_joints doubles (3 for the end-effector vectors) owned
// by whatever made the view; a view never owns memory.
#include <cstdint>
#include <string_view>

namespace lvi::wire {

// The loop timing stamps a state carries (joint_state_t, "Loop timing stamps"): CLOCK_MONOTONIC
// ns of the plant's host, 0 = not taken (timed_command_seq -1: no command applied yet). Their one
// declaration: JointStateView holds them, and so does the controller's StateMeta
// (controller/lcm/controller_lcm.h), which copies them from the view as one struct.
struct StateLoopStamps {
  int64_t step_done_mono_ns = 0;
  int64_t publish_mono_ns = 0;
  int64_t prev_sent_mono_ns = 0;
  int64_t timed_command_seq = -1;
  int64_t command_receive_mono_ns = 0;
  int64_t command_apply_mono_ns = 0;
};

// joint_state_t (lcmtypes/joint_state_t.lcm documents each field); the loop timing stamps are
// its StateLoopStamps base.
struct JointStateView : StateLoopStamps {
  int64_t utime_us = 0;               // plant time
  int64_t seq = 0;
  int64_t publish_wall_utime_us = 0;  // since the Unix epoch; <= 0 unknown
  int32_t num_joints = 0;
  const double* q_rad = nullptr;
  const double* qd_rad_s = nullptr;
  const double* tau_nm = nullptr;     // applied
  int32_t mode = 0;
  int32_t flags = 0;
  int64_t last_command_seq = -1;
  int64_t active_session_id = 0;
  int64_t rejected_commands = 0;
  int64_t plant_session_id = 0;
  int64_t unauthenticated_commands = 0;
  int64_t challenge = 0;              // the controller challenge this state answers
  int64_t late_cycles = 0;            // real time: plant periods skipped, since start
  int64_t watchdog_trips = 0;         // RUNNING -> SAFE transitions, since start
};

// joint_command_t.FLAG_HELLO (checked against the lcm-gen constant in wire_view.cc).
inline constexpr int32_t kCommandFlagHello = 1;

// joint_command_t.
struct JointCommandView {
  int64_t utime_us = 0;               // controller task time
  int64_t seq = 0;
  int64_t state_seq = 0;
  int64_t session_id = 0;
  int64_t publish_wall_utime_us = 0;  // since the Unix epoch; <= 0 unknown
  int64_t plant_session_id = 0;
  int32_t num_joints = 0;
  const double* tau_nm = nullptr;
  int32_t flags = 0;                  // FLAG_HELLO: an announcement, not a command
};

// control_status_t.
struct ControlStatusView {
  int64_t utime_us = 0;
  int64_t command_seq = 0;
  int64_t state_seq = 0;
  int64_t session_id = 0;
  std::string_view scheme;
  std::string_view solver_status;
  int32_t iterations = 0;
  double kkt_residual = 0.0;          // may be +inf (infeasible)
  double solve_us = 0.0;
  double tick_us = 0.0;
  bool fallback = false;
  const double* ee_position_m = nullptr;   // 3 values
  const double* ee_reference_m = nullptr;  // 3 values
  double ee_error_m = 0.0;
  int64_t deadline_misses = 0;
  int64_t rejected_states = 0;
  int64_t unauthenticated_states = 0;
  // Loop timing stamps, CLOCK_MONOTONIC ns (0 = not taken): the state's two (plant host), then
  // the controller's.
  int64_t state_step_done_mono_ns = 0;
  int64_t state_publish_mono_ns = 0;
  int64_t state_arrival_mono_ns = 0;
  int64_t state_decoded_mono_ns = 0;
  int64_t tick_start_mono_ns = 0;
  int64_t step_done_mono_ns = 0;
  int64_t command_signed_mono_ns = 0;
  int64_t command_sent_mono_ns = 0;
  int64_t target_seq = -1;            // [targets]: -1 none
  int8_t target_state = 0;            // 0 none, 1 moving, 2 reached, 3 given up
  double target_distance = 0.0;       // m
  int64_t plant_missing_events = 0;   // the controller's count, since it started
  int32_t num_joints = 0;
  const double* x = nullptr;          // rad/s^2 (acceleration level) or rad/s (velocity level)
  const double* qdd_rad_s2 = nullptr;
};

// task_target_t.
struct TaskTargetView {
  int64_t utime_us = 0;
  int64_t seq = 0;
  int64_t session_id = 0;
  std::string_view frame;
  const double* position_m = nullptr;  // 3 values
  bool has_rotation = false;
  const double* rotation = nullptr;    // 3 values, rad
  double max_speed = 0.0;              // m/s
  double max_acceleration = 0.0;       // m/s^2
};

}  // namespace lvi::wire
