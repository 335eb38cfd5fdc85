#include "plant/command_filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lvi::plant {

const char* ToString(Mode m) {
  switch (m) {
    case Mode::kWaiting: return "waiting";
    case Mode::kRunning: return "running";
    case Mode::kSafe: return "safe";
  }
  return "unknown";
}

const char* ToString(RejectReason r) {
  switch (r) {
    case RejectReason::kNone: return "none";
    case RejectReason::kJointCount: return "joint_count";
    case RejectReason::kNonFinite: return "non_finite";
    case RejectReason::kWrongSession: return "wrong_session";
    case RejectReason::kDuplicateSeq: return "duplicate_seq";
    case RejectReason::kStaleSeq: return "stale_seq";
    case RejectReason::kWrongPlant: return "wrong_plant";
    case RejectReason::kRetiredSession: return "retired_session";
    case RejectReason::kCount: break;
  }
  return "unknown";
}

CommandFilter::CommandFilter(int n, const FilterSettings& settings)
    : n_(n), settings_(settings) {
  if (n < 1) throw std::invalid_argument("expected at least 1 joint, got " + std::to_string(n));
  if (!(settings.watchdog_timeout > 0.0) || !std::isfinite(settings.watchdog_timeout)) {
    throw std::invalid_argument("expected watchdog_timeout > 0 s, got " +
                                std::to_string(settings.watchdog_timeout));
  }
  tau_ = Eigen::VectorXd::Zero(n);
}

RejectReason CommandFilter::Offer(const wire::JointCommandView& cmd, double t) {
  RejectReason r = RejectReason::kNone;
  if (cmd.num_joints != n_ || (n_ > 0 && cmd.tau_nm == nullptr)) {
    r = RejectReason::kJointCount;
  } else {
    for (int i = 0; i < n_; ++i) {
      if (!std::isfinite(cmd.tau_nm[i])) {
        r = RejectReason::kNonFinite;
        break;
      }
    }
  }
  bool takeover = false;
  const bool hello = IsHello(cmd);
  if (r == RejectReason::kNone && hello) {
    r = OfferHello(cmd);
  } else if (r == RejectReason::kNone) {
    if (settings_.plant_session_id != 0 && cmd.plant_session_id != settings_.plant_session_id) {
      r = RejectReason::kWrongPlant;
    } else if (cmd.session_id == 0) {
      r = RejectReason::kWrongSession;
    } else if (cmd.session_id != session_) {
      // A live session keeps the arm; a new one may take over a waiting or safe plant, unless
      // it held the arm before and was replaced (then it is a replay or a zombie).
      if (mode_ == Mode::kRunning) {
        r = RejectReason::kWrongSession;
      } else if (IsRetired(cmd.session_id)) {
        r = RejectReason::kRetiredSession;
      } else {
        takeover = true;
      }
    } else if (cmd.seq == last_seq_) {
      r = RejectReason::kDuplicateSeq;
    } else if (cmd.seq < last_seq_) {
      r = RejectReason::kStaleSeq;
    }
  }
  last_reason_ = r;
  if (r != RejectReason::kNone) {
    ++counters_.rejected;
    ++counters_.by_reason[static_cast<size_t>(r)];
    return r;
  }
  if (hello) {
    challenge_ = cmd.session_id;
    ++counters_.hellos;
    return r;
  }
  if (takeover) {
    if (session_ != 0) {
      retired_[static_cast<size_t>(retired_next_)] = session_;
      retired_next_ = (retired_next_ + 1) % kRetiredSessionSlots;
    }
    session_ = cmd.session_id;
    ++counters_.sessions;
  }
  challenge_ = session_;
  for (int i = 0; i < n_; ++i) tau_[i] = cmd.tau_nm[i];
  last_seq_ = cmd.seq;
  last_state_seq_ = cmd.state_seq;
  last_accept_t_ = t;
  mode_ = Mode::kRunning;
  ++counters_.accepted;
  return r;
}

bool CommandFilter::IsHello(const wire::JointCommandView& cmd) {
  return (cmd.flags & wire::kCommandFlagHello) != 0;
}

RejectReason CommandFilter::OfferHello(const wire::JointCommandView& cmd) const {
  if (cmd.plant_session_id != 0 && settings_.plant_session_id != 0 &&
      cmd.plant_session_id != settings_.plant_session_id) {
    return RejectReason::kWrongPlant;
  }
  if (cmd.session_id == 0) return RejectReason::kWrongSession;
  // A live session keeps the arm and the challenge: a second controller cannot make the plant
  // answer it (and so cannot even plan) while the first one runs.
  if (mode_ == Mode::kRunning && cmd.session_id != session_) return RejectReason::kWrongSession;
  if (IsRetired(cmd.session_id)) return RejectReason::kRetiredSession;
  return RejectReason::kNone;
}

bool CommandFilter::IsRetired(int64_t session) const {
  if (session == 0) return false;
  for (int64_t s : retired_) {
    if (s == session) return true;
  }
  return false;
}

Mode CommandFilter::Update(double t) {
  if (mode_ == Mode::kRunning && t - last_accept_t_ > settings_.watchdog_timeout) {
    mode_ = Mode::kSafe;
    ++counters_.watchdog_trips;
  }
  return mode_;
}

}  // namespace lvi::plant
