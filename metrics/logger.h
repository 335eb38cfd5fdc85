#pragma once
// Logger: subscribes to every channel of an lcm::LCM, writes each message it receives to
// an LCM event log (playable by lcm-logplayer), decodes the lvi types on the configured
// channels, checks them and feeds RunMetrics, and writes RunMetrics' per-tick rows to CSV.
//
// What goes to the event log: every message that authenticates (lvi channels: a valid MAC;
// with --insecure every message does), whether or not it decodes; messages that do not (a
// failed MAC, or any message on another channel) only while their total stays within
// kUnverifiedRecordBytes: beyond it they are counted (unverified_not_recorded()) and not
// written, so traffic without the key cannot fill the disk.
//
// Authentication (lvi/wire_auth.h): on the three lvi channels the MAC is checked before any
// field is read. A message that fails is counted per channel and reason (unauthenticated())
// and given to nothing else: the metrics (ticks, limits, loss, reordering, sessions) see only
// authenticated messages, so traffic without the key cannot poison them. A message that fails to decode (truncated, wrong
// fingerprint) or is inconsistent (joint count differs from the limits, NaN/Inf) is counted
// as rejected for its channel and not given to the metrics. Exceptions never leave the
// LCM callback: they are caught and counted (handler_errors()).
//
// The logger owns no clock: it dates each message with LCM's receive time
// (ReceiveBuffer::recv_utime), which is also the event log timestamp.
//
// Sessions: the plant applies the commands of one controller session at a time (joint_state_t
// active_session_id; plant/command_filter.h rule 3: while a session is in force, mode RUNNING,
// another session's commands are rejected). A good command or status whose session_id differs
// from the active_session_id of the newest accepted state while that state's mode is
// MODE_RUNNING (and its active_session_id is non-zero) is a foreign session's: it goes to the
// event log but not to the metrics (no tick, no torque-limit check, no timing sample), and is
// counted in foreign_session_commands() / foreign_session_statuses(). In MODE_WAITING or
// MODE_SAFE a new session may take over, so its messages count as the applied session's; so do
// all messages before the first accepted state (nothing known about the plant yet).

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_view.h"
#include "metrics/run_metrics.h"

namespace lvi::tools {

struct LoggerSettings {
  std::string state_channel = lvi::kStateChannel;
  std::string command_channel = lvi::kCommandChannel;
  std::string status_channel = lvi::kStatusChannel;
  std::string target_channel = lvi::kTargetChannel;
  std::string event_log_path;  // empty: no event log
  std::string csv_path;        // empty: no CSV
  wire::Authenticator auth;    // no key by default (tests); lvi_logger sets --key-file/--insecure
};

struct ChannelCounters {
  int64_t received = 0;
  int64_t rejected = 0;          // authenticated, but malformed or inconsistent
  int64_t unauthenticated = 0;   // failed the MAC check (lvi channels only)
  int64_t bytes = 0;
};

// Streamed targets (task_target_t on target_channel) as the logger sees them, checked the way
// the controller checks them where the bus tells enough (the frame is not checked: the logger
// does not know the scenario's task frame), beside the controller's own counts: received =
// authenticated and decoded; rejected by reason; accepted = the rest. The session is the one of
// the newest status; a new session starts the seq order over. (Reached / given up come from the
// statuses: RunMetrics' "targets".)
struct TargetTally {
  int64_t received = 0, accepted = 0, unauthenticated = 0;
  int64_t malformed = 0;      // authenticated, but truncated or undecodable
  int64_t non_finite = 0;     // a position, rotation or limit not finite
  int64_t bad_limit = 0;      // max_speed or max_acceleration < 0
  int64_t stale_session = 0;  // session_id is not the one of the newest status
  int64_t out_of_order = 0;   // seq not above the last accepted one of that session
  int64_t with_rotation = 0;  // accepted ones that carry a rotation
};

class Logger {
 public:
  static constexpr int kQueueCapacity = 200000;  // messages queued in LCM before it drops

  // Unauthenticated bytes (failed MAC, other channels) written to the event log at most.
  static constexpr int64_t kUnverifiedRecordBytes = 1 << 20;

  // Subscribes to ".*" on `lcm` and opens the outputs; throws std::runtime_error if a file
  // cannot be opened. `metrics` must outlive the Logger.
  Logger(lcm::LCM& lcm, RunMetrics& metrics, LoggerSettings settings);
  // Without a subscription: the caller hands every message to Handle() (lvi_logger on its udpm
  // bus, common/transport/udpm_bus.h).
  Logger(RunMetrics& metrics, LoggerSettings settings);
  ~Logger();
  Logger(const Logger&) = delete;
  Logger& operator=(const Logger&) = delete;

  // Flushes the event log and the CSV to the OS (call periodically and at the end).
  void Flush();
  // Emits the last pending CSV row and flushes. Call once when the run ends.
  void Finish();

  // The per-message path (the LCM callback calls it): event log, then the checked reader of the
  // channel (lvi/wire_view.h), then the metrics. Never throws; heap-free once every channel
  // seen has its counters and the event log has written one event of each channel name
  // (tests/tools/logger_alloc_test.cc).
  void Handle(const std::string& channel, const void* data, int len, int64_t recv_utime) noexcept;

  int64_t messages_received() const { return messages_received_; }
  int64_t last_recv_utime() const { return last_recv_utime_; }
  int64_t handler_errors() const { return handler_errors_; }
  int64_t event_log_errors() const { return event_log_errors_; }
  const std::map<std::string, ChannelCounters>& channels() const { return channels_; }
  // Good commands / statuses of a session the plant was not applying (see the header comment).
  int64_t foreign_session_commands() const { return foreign_session_commands_; }
  int64_t foreign_session_statuses() const { return foreign_session_statuses_; }
  // Messages on the lvi channels that failed the MAC check, by reason (all channels together).
  const wire::AuthCounters& auth() const { return auth_; }
  const TargetTally& targets() const { return targets_; }
  // Unauthenticated messages (and their bytes) not written to the event log: over the cap.
  int64_t unverified_not_recorded() const { return unverified_not_recorded_; }
  int64_t unverified_not_recorded_bytes() const { return unverified_not_recorded_bytes_; }
  int64_t unverified_recorded_bytes() const { return unverified_recorded_bytes_; }

 private:
  void OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  // Checks and hands to the metrics; true when the message authenticated (lvi channels).
  bool Dispatch(const std::string& channel, const void* data, int len, int64_t recv_utime);
  void Open();
  // True when the newest accepted state says the plant is applying another session.
  bool IsForeignSession(int64_t session_id) const;
  // task_target_t on target_channel; true when it authenticated.
  bool OnTarget(const std::string& channel, const void* data, int len);
  // A status of the current session: the controller session targets must carry.
  void OnTargetSession(int64_t session_id);
  // The counters of `channel`; once kMaxChannels names are known, every new name shares the
  // "(other)" entry, so forged traffic on many channels cannot grow the map without bound.
  ChannelCounters& CountersFor(const std::string& channel);

  lcm::LCM* lcm_ = nullptr;
  RunMetrics& metrics_;
  LoggerSettings settings_;
  lcm::Subscription* sub_ = nullptr;
  std::unique_ptr<lcm::LogFile> log_;
  std::ofstream csv_;
  lcm::LogEvent event_{};

  wire::StateReader state_;
  wire::CommandReader command_;
  wire::StatusReader status_;
  wire::TargetReader target_;
  TargetTally targets_;
  bool have_status_session_ = false;
  int64_t status_session_ = 0;
  int64_t last_target_seq_ = 0;  // the last accepted target of the session
  bool have_target_ = false;

  static constexpr std::size_t kMaxChannels = 64;
  std::map<std::string, ChannelCounters> channels_;
  int64_t messages_received_ = 0;
  int64_t last_recv_utime_ = 0;
  int64_t handler_errors_ = 0;
  int64_t event_log_errors_ = 0;
  // From the newest accepted state.
  bool have_plant_state_ = false;
  int32_t plant_mode_ = 0;
  int64_t plant_active_session_ = 0;
  int64_t foreign_session_commands_ = 0;
  int64_t foreign_session_statuses_ = 0;
  wire::AuthCounters auth_;
  int64_t unverified_recorded_bytes_ = 0;
  int64_t unverified_not_recorded_ = 0;
  int64_t unverified_not_recorded_bytes_ = 0;
};

}  // namespace lvi::tools
