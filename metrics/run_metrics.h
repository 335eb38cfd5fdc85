#pragma once
// Run metrics: the pure core behind lvi_logger's summary and per-tick CSV, shared with the
// in-process simulator (lvi_sim).
//
// Feed it decoded messages in the order they were received, each with its receive time
// (passed in: this code never reads a clock and knows nothing of LCM). It computes timing,
// message loss, per-joint hard-limit violations, end-effector error, solver statistics and
// divergence, emits one TickRow per control tick (command), and builds the summary JSON.
//
// Time bases
//   * "Run time" t (s) is plant time: joint_state_t.utime / 1e6. Events from a command or
//     a status are dated with the plant time of the state they answer (state_seq), looked
//     up in a small ring of recent states; if that state was never received, with the
//     latest plant time seen.
//   * Wall-clock fields (publish_wall_utime, recv_utime) are microseconds since the Unix
//     epoch. A value <= 0 means "unknown" (the simulator has none) and is skipped.
//
// Timing definitions (all microseconds)
//   period   = command[k].publish_wall_utime - command[k-1].publish_wall_utime over
//              successive received commands of one session.
//   latency  = command.publish_wall_utime - state(command.state_seq).publish_wall_utime
//              (state -> command on the wall clock; skipped if that state was not seen).
//   compute  = control_status_t.tick_us;   solve = control_status_t.solve_us.
//   hops_us  = the loop's hop breakdown (common/transport/loop_timing.h) from the statuses'
//              CLOCK_MONOTONIC stamps and the states' echo of the plant's (the same figures as
//              lvi_controller's summary "hops_us", seen from the bus).
//   period jitter = |period - nominal|, nominal = 1e6 / rate_hz (or the median period
//              when the rate is unknown).
//
// Timing statistics use fixed memory (common/stats/histogram.h, one histogram per quantity,
// allocated in the constructor): count and max are exact, p50/p90/p99/p999 are nearest-rank
// estimates with relative error < 1/128 = 0.78 % (never above the true value; exact for values
// on a bucket boundary, e.g. integers below 256, and for the largest sample). Jitter is filled
// online when MetricsSettings::rate_hz > 0 and Summary's RunInfo::rate_hz is 0 or the same;
// otherwise it is derived at Summary() from the period buckets (absolute error up to
// period / 128 more; its max is exact either way). Nothing grows with the number of messages.
//
// Loss: messages_lost = gaps in state seq + gaps in command seq (within one session). A
// re-published state (same seq) and a re-sent command or status (same seq) are neither lost
// nor counted twice (no tick, no CSV row, no timing sample); a new command session_id starts a
// new session. Status gaps (by command_seq) are reported separately.
// Plant runs are keyed on joint_state_t.plant_session_id (the plant's random run id), never on
// seq 0: a state of the current run whose seq goes backwards (seq 0 included) is reordered, not a
// restart; a state of another run starts a new run (plant_restarts) only when that run was never
// seen (the last kOldRuns runs are remembered) and its publish_wall_utime is later than every
// state seen so far (or 0: no wall clock); otherwise it is a recording of an earlier run,
// counted in states_replayed and ignored. So replays never add restarts nor inflate loss.
// Hellos (joint_command_t.FLAG_HELLO) are counted (hellos) and otherwise ignored.
//
// Limit violations (hard limits from the URDF, via Limits):
//   position     q < q_min - tol or q > q_max + tol          per state
//   velocity     |qd| > qd_max + tol                         per state
//   acceleration |qdd_fd| > qdd_max + tol, qdd_fd = (qd_k - qd_{k-1}) / (t_k - t_{k-1}),
//                the finite difference of successive measured velocities over plant time
//                (needs two states with increasing utime)  per state
//   torque       |tau_cmd| > tau_max + tol (commanded torque)  per command
//   The summary's limit_violations.{kind} counts messages (ticks) with any joint past the
//   limit; limit_details.{kind}[joint] gives count, worst excess (limit units) and first
//   run time.
//
// Divergence (first one wins, time in run time): |qd_i| > velocity_factor * qd_max_i,
// |tau_cmd_i| > torque_factor * tau_max_i, ee_error > ee_error_m, or a state rejected for
// non-finite values.
//
// Allocation: per-message calls allocate only on the first status with a new solver_status
// string (at most kMaxSolverStatusNames distinct names are kept; further ones are counted
// under "(other)"). Summary() allocates.
//
// Errors: the constructor throws std::invalid_argument on inconsistent limits. On*()
// calls never throw on message content: sizes and values must already be checked by the
// adapter (the logger reads through lvi/wire_view.h's readers, which check them).

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/stats/histogram.h"
#include "common/transport/loop_timing.h"
#include "lvi/message_views.h"

namespace lvi::tools {

// Hard limits per joint; every vector has the same size n >= 1. +inf disables a check.
// Per joint; a prismatic joint's values are in m, m/s, m/s^2 and N.
struct Limits {
  std::vector<double> q_min, q_max;  // rad
  std::vector<double> qd_max;        // rad/s, symmetric
  std::vector<double> qdd_max;       // rad/s^2, symmetric
  std::vector<double> tau_max;       // N*m, symmetric
  std::vector<bool> prismatic;       // which joints are prismatic; empty = all revolute
  int size() const { return static_cast<int>(q_min.size()); }
};

struct MetricsSettings {
  double rate_hz = 0.0;                  // nominal control rate for jitter; 0 = unknown
  double limit_tolerance = 1e-9;         // absolute slack before a limit counts as violated
  double divergence_velocity_factor = 3.0;
  double divergence_torque_factor = 3.0;
  double divergence_ee_error_m = 0.1;
};

// Views of decoded messages (pointers valid for the call only; lvi/message_views.h): the one
// view struct per message type, made by the checked readers of lvi/wire_view.h (the logger) or
// by lvi::wire::ViewOf (lvi_sim). Arrays have num_joints entries.
using StateView = wire::JointStateView;
using CommandView = wire::JointCommandView;
using StatusView = wire::ControlStatusView;

enum class Channel { kState = 0, kCommand = 1, kStatus = 2 };
const char* ToString(Channel c);

enum class RejectReason { kDecode = 0, kSize = 1, kNonFinite = 2 };
const char* ToString(RejectReason r);

// One CSV row per control tick (command). NaN = not available. Units in WriteCsvHeader.
struct TickRow {
  double t_s = 0.0;                 // run (plant) time of the answered state, s
  double controller_t_s = 0.0;      // command.utime / 1e6, s
  int64_t command_seq = -1;
  int64_t state_seq = -1;
  double period_us = 0.0;
  double latency_us = 0.0;
  double compute_us = 0.0;
  double solve_us = 0.0;
  int64_t iterations = -1;
  std::string solver_status;        // empty if no status for this tick
  double kkt_residual = 0.0;
  int fallback = -1;                // -1 unknown
  double ee_error_m = 0.0;
  int64_t deadline_misses = -1;
  std::vector<double> q, qd, qdd, tau_cmd;  // size n each
  double ref_m[3] = {0.0, 0.0, 0.0};         // the reference position r_d (status ee_reference), m
};

// The CSV's columns for n joints, each joint's unit in its name: q{i}_rad, qd{i}_rad_s,
// qdd{i}_rad_s2, tau_cmd{i}_nm, or for a joint that `prismatic` marks q{i}_m, qd{i}_m_s,
// qdd{i}_m_s2, tau_cmd{i}_n (a force). `prismatic` empty = all revolute; else it has n values.
void WriteCsvHeader(std::ostream& os, int n, const std::vector<bool>& prismatic = {});
void WriteCsvRow(std::ostream& os, const TickRow& row);

struct JointViolation {
  int64_t count = 0;
  double worst_excess = 0.0;        // amount beyond the limit, in the limit's unit
  double first_time_s = 0.0;        // valid if count > 0
};

struct ViolationKind {
  int64_t ticks = 0;                // messages with any joint past the limit
  std::vector<JointViolation> joints;
};

// Labels of the run that the metrics cannot know (given by the caller).
struct RunInfo {
  std::string scenario;
  std::string scheme;               // empty: taken from the statuses
  std::string mode;                 // lockstep | realtime | sim
  double rate_hz = 0.0;
  bool completed = false;
};

class RunMetrics {
 public:
  using RowSink = std::function<void(const TickRow&)>;
  static constexpr std::size_t kMaxSolverStatusNames = 64;

  explicit RunMetrics(Limits limits, MetricsSettings settings = {});

  void SetRowSink(RowSink sink) { sink_ = std::move(sink); }

  // Returns true when s is the newest state of the current plant run (false: re-published,
  // out of order, or of an earlier run: see "Plant runs" above).
  bool OnState(const StateView& s, int64_t recv_utime);
  void OnCommand(const CommandView& c, int64_t recv_utime);
  void OnStatus(const StatusView& s, int64_t recv_utime);
  void OnRejected(Channel channel, RejectReason reason);
  // Emits the last tick's row if its status never came. Idempotent.
  void Finish();

  // --- results -------------------------------------------------------------------------
  int num_joints() const { return n_; }
  const std::vector<bool>& prismatic() const { return limits_.prismatic; }  // Limits::prismatic
  int64_t ticks() const { return commands_received_; }
  int64_t states_received() const { return states_received_; }
  int64_t statuses_received() const { return statuses_received_; }
  int64_t states_lost() const { return states_lost_; }
  int64_t commands_lost() const { return commands_lost_; }
  int64_t statuses_lost() const { return statuses_lost_; }
  // Saturates at INT64_MAX (so do the counts it adds): no hostile seq can wrap it.
  int64_t messages_lost() const {
    return states_lost_ > INT64_MAX - commands_lost_ ? INT64_MAX : states_lost_ + commands_lost_;
  }
  int64_t rejected(Channel c) const { return rejected_[static_cast<int>(c)]; }
  bool diverged() const { return diverged_; }
  double divergence_time_s() const { return divergence_time_s_; }
  const std::string& divergence_reason() const { return divergence_reason_; }
  double ee_error_max_m() const { return ee_error_max_; }
  double ee_error_rms_m() const;
  double last_run_time_s() const { return last_state_t_s_; }
  double last_controller_time_s() const { return last_controller_t_s_; }
  double duration_s() const;
  int64_t deadline_misses() const { return deadline_misses_; }
  // The plant's own counts (joint_state_t.late_cycles, watchdog_trips: the largest of each plant
  // run, summed over the runs) and the controller's plant-missing events (largest reported).
  int64_t plant_late_cycles() const { return late_cycles_done_ + late_cycles_run_; }
  int64_t plant_watchdog_trips() const { return watchdog_trips_done_ + watchdog_trips_run_; }
  int64_t plant_missing_events() const { return plant_missing_events_; }
  const ViolationKind& position() const { return viol_[0]; }
  const ViolationKind& velocity() const { return viol_[1]; }
  const ViolationKind& acceleration() const { return viol_[2]; }
  const ViolationKind& torque() const { return viol_[3]; }
  const std::vector<double>& max_abs_torque() const { return max_abs_tau_; }
  const std::map<std::string, int64_t, std::less<>>& solver_status_counts() const { return status_counts_; }
  const std::string& scheme_seen() const { return scheme_seen_; }

  // The summary JSON (keys in docs/RUNNING.md).
  nlohmann::json Summary(const RunInfo& info) const;

 private:
  struct StateSlot {
    int64_t seq = -1;
    int64_t utime = 0;
    int64_t publish_wall_utime = 0;
    std::vector<double> q, qd, qdd;  // qdd: FD acceleration (NaN if unknown)
  };
  enum Kind { kPosition = 0, kVelocity = 1, kAcceleration = 2, kTorque = 3 };

  bool IsNewRun(const StateView& s) const;
  void RememberRun(int64_t run);
  const StateSlot* FindState(int64_t seq) const;
  double TimeOfState(int64_t state_seq) const;
  void Diverge(double t, const std::string& reason);
  // Records a violation of `excess` (> 0) for joint i; returns true.
  void Violate(Kind kind, int i, double excess, double t);
  void EmitPending();
  nlohmann::json JitterJson(double info_rate_hz) const;  // period_jitter_us of the summary

  Limits limits_;
  MetricsSettings settings_;
  int n_ = 0;
  RowSink sink_;

  static constexpr int kRing = 256;
  std::vector<StateSlot> ring_;

  // States.
  int64_t states_received_ = 0, states_lost_ = 0, states_republished_ = 0, states_reordered_ = 0;
  int64_t plant_restarts_ = 0, states_replayed_ = 0, hellos_ = 0;
  int64_t late_cycles_done_ = 0, late_cycles_run_ = 0;        // finished plant runs; this one
  int64_t watchdog_trips_done_ = 0, watchdog_trips_run_ = 0;
  int64_t plant_missing_events_ = 0;
  int64_t plant_run_ = 0, newest_state_wall_ = 0;
  static constexpr int kOldRuns = 16;
  std::array<int64_t, kOldRuns> old_runs_{};
  int old_run_next_ = 0;
  bool have_state_ = false;
  int64_t last_state_seq_ = -1, last_state_utime_ = 0;
  std::vector<double> last_qd_, qdd_scratch_;
  bool have_qd_ = false;
  int64_t first_state_utime_ = 0;
  double last_state_t_s_ = 0.0;

  // Commands.
  int64_t commands_received_ = 0, commands_lost_ = 0, commands_reordered_ = 0, sessions_ = 0;
  bool have_command_ = false;
  int64_t session_id_ = 0, last_command_seq_ = -1, last_command_wall_ = 0;
  int64_t first_command_utime_ = 0, last_command_utime_ = 0;
  double last_controller_t_s_ = 0.0;
  std::vector<double> max_abs_tau_;

  // Statuses.
  int64_t statuses_received_ = 0, statuses_lost_ = 0, statuses_repeated_ = 0, fallback_ticks_ = 0;
  bool have_status_ = false;
  int64_t last_status_command_seq_ = -1, status_session_id_ = 0;
  int64_t deadline_misses_ = 0, controller_rejected_states_ = 0;
  double ee_error_max_ = 0.0, ee_error_sq_sum_ = 0.0;
  int64_t ee_error_count_ = 0;
  double kkt_max_ = 0.0;
  bool have_kkt_ = false;
  std::map<std::string, int64_t, std::less<>> status_counts_;
  std::string scheme_seen_;
  // [targets] (control_status_t target_seq / target_state): targets seen, reached, given up,
  // and the time from the first status with a seq to the first that says reached (state time).
  void OnTargetStatus(const StatusView& s, double t);
  int64_t target_seq_ = -1, targets_seen_ = 0, targets_reached_ = 0, targets_given_up_ = 0;
  int8_t target_state_ = 0;
  double target_start_t_ = 0.0, max_reach_s_ = 0.0;
  std::array<double, 64> reach_s_{};  // the first 64 reach times

  // Timing: fixed-size histograms (see the header comment); jitter_us_ is filled online
  // against online_nominal_us_ (0: unknown at construction).
  stats::Histogram period_us_, latency_us_, compute_us_, solve_us_, iterations_, jitter_us_;
  double online_nominal_us_ = 0.0;
  // The hop breakdown (summary "hops_us"): statuses' stamps paired with the states' echo.
  transport::LoopTimer timer_;

  int64_t rejected_[3] = {0, 0, 0};
  int64_t rejected_reason_[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};

  ViolationKind viol_[4];

  bool diverged_ = false;
  double divergence_time_s_ = 0.0;
  std::string divergence_reason_;

  bool pending_ = false;
  TickRow row_;
};

// Limits checked for consistency (same sizes, n >= 1, q_min <= q_max, non-negative maxima);
// throws std::invalid_argument naming the field otherwise.
void CheckLimits(const Limits& limits);

// Writes `j` to `path` atomically (temporary file + rename); throws std::runtime_error.
void WriteJsonFile(const std::string& path, const nlohmann::json& j);

}  // namespace lvi::tools
