// RunMetrics on synthetic message streams: violations (count, worst excess, first time),
// loss from sequence gaps, percentiles, timing, divergence, CSV rows, summary keys, and no
// allocation per tick.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/stats/histogram.h"
#include "tests/common/alloc_counter.h"
#include "metrics/run_metrics.h"
#include "lvi/wire_view.h"

namespace lvi::tools {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Limits TwoJointLimits() {
  Limits l;
  l.q_min = {-1.0, -2.0};
  l.q_max = {1.0, 2.0};
  l.qd_max = {1.0, 1.0};
  l.qdd_max = {10.0, kInf};
  l.tau_max = {5.0, 50.0};
  return l;
}

class RunMetricsTest : public ::testing::Test {
 protected:
  RunMetricsTest() : dut_(TwoJointLimits()) {}

  // State with plant time t_ms (ms) and wall time = 1e9 + 1000 * seq us.
  void State(int64_t seq, double t_ms, std::vector<double> q, std::vector<double> qd,
             int64_t wall = -1) {
    q_ = std::move(q);
    qd_ = std::move(qd);
    tau_.assign(q_.size(), 0.0);
    StateView s;
    s.utime_us = static_cast<int64_t>(std::llround(t_ms * 1000.0));
    s.seq = seq;
    s.publish_wall_utime_us = wall >= 0 ? wall : 1000000000 + 1000 * seq;
    s.num_joints = static_cast<int>(q_.size());
    s.q_rad = q_.data();
    s.qd_rad_s = qd_.data();
    s.tau_nm = tau_.data();
    s.plant_session_id = run_;
    s.late_cycles = late_;
    s.watchdog_trips = trips_;
    dut_.OnState(s, s.publish_wall_utime_us + 10);
  }

  void Command(int64_t seq, int64_t state_seq, std::vector<double> tau, int64_t wall = -1,
               int64_t session = 7) {
    ctau_ = std::move(tau);
    CommandView c;
    c.utime_us = 1000 * seq;
    c.seq = seq;
    c.state_seq = state_seq;
    c.session_id = session;
    c.publish_wall_utime_us = wall >= 0 ? wall : 1000000000 + 1000 * state_seq + 150;
    c.num_joints = static_cast<int>(ctau_.size());
    c.tau_nm = ctau_.data();
    dut_.OnCommand(c, c.publish_wall_utime_us + 10);
  }

  void Status(int64_t command_seq, int64_t state_seq, double ee_error, double tick_us = 100.0,
              double solve_us = 50.0, const char* status = "solved", int32_t iterations = 10,
              double kkt = 1e-9, int64_t session = 7) {
    StatusView s;
    s.utime_us = 1000 * command_seq;
    s.command_seq = command_seq;
    s.state_seq = state_seq;
    s.session_id = session;
    s.scheme = "mtn";
    s.solver_status = status;
    s.iterations = iterations;
    s.kkt_residual = kkt;
    s.solve_us = solve_us;
    s.tick_us = tick_us;
    s.ee_error_m = ee_error;
    s.plant_missing_events = missing_;
    dut_.OnStatus(s, 0);
  }

  // One well-behaved tick: state k at k ms, command k, status k.
  void Tick(int64_t k, double ee = 1e-5) {
    State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
    Command(k, k, {1.0, 2.0});
    Status(k, k, ee);
  }

  RunMetrics dut_;
  std::vector<double> q_, qd_, tau_, ctau_;
  int64_t run_ = 1;  // plant_session_id of the states State() makes
  int64_t late_ = 0, trips_ = 0;  // joint_state_t.late_cycles, watchdog_trips of those states
  int64_t missing_ = 0;           // control_status_t.plant_missing_events of Status()
};

// The plant's late cycles and watchdog trips come from its states (counts since that plant run
// started): the largest of each run, summed over the runs; a replayed state of an earlier run
// adds nothing. The controller's plant-missing events: the largest any status reported. Without
// them a summary could say 0 misses while the plant skipped periods (docs/SECURITY.md).
TEST_F(RunMetricsTest, PlantAndControllerCountersComeFromTheMessages) {
  run_ = 5;
  for (int64_t k = 0; k < 50; ++k) {
    late_ = k / 10;          // 0 .. 4
    trips_ = k >= 40 ? 1 : 0;
    State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  }
  run_ = 6;  // a new plant run: its counters start again
  for (int64_t k = 0; k < 30; ++k) {
    late_ = k / 10;          // 0 .. 2
    trips_ = k >= 20 ? 2 : 0;
    State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0}, 1001000000 + 1000 * k);
  }
  run_ = 5;  // run 5 replayed with forged-looking counters: a replay, ignored
  late_ = 999;
  trips_ = 999;
  for (int64_t k = 0; k < 10; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  run_ = 6;
  late_ = 1;  // an out-of-order state of the current run changes nothing either
  State(3, 3.0, {0.1, 0.2}, {0.0, 0.0}, 1001000000 + 3000);
  missing_ = 2;
  Status(0, 0, 1e-5);
  missing_ = 1;  // an older status (reordered): the largest stays
  Status(1, 1, 1e-5);
  EXPECT_EQ(dut_.plant_late_cycles(), 4 + 2);
  EXPECT_EQ(dut_.plant_watchdog_trips(), 1 + 2);
  EXPECT_EQ(dut_.plant_missing_events(), 2);
  const nlohmann::json j = dut_.Summary(RunInfo{});
  EXPECT_EQ(j["plant_late_cycles"], 6);
  EXPECT_EQ(j["plant_watchdog_trips"], 3);
  EXPECT_EQ(j["plant_missing_events"], 2);
}

// Plant runs are keyed on the plant's run id, not on seq 0 (docs/SECURITY.md): a recorder
// replaying the genuine seq-0 state (80 copies) adds no restart and no loss.
TEST_F(RunMetricsTest, AReplayedSeqZeroStateIsNeitherARestartNorALoss) {
  for (int64_t k = 0; k < 100; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  for (int i = 0; i < 80; ++i) State(0, 0.0, {0.1, 0.2}, {0.0, 0.0});  // the same bytes again
  for (int64_t k = 100; k < 200; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  const nlohmann::json j = dut_.Summary(RunInfo{});
  EXPECT_EQ(j["messages"]["plant_restarts"], 0);
  EXPECT_EQ(j["messages"]["states_out_of_order"], 80);
  EXPECT_EQ(dut_.states_lost(), 0);
  EXPECT_EQ(dut_.messages_lost(), 0);
}

// A new run (never seen, published later than everything so far) is a restart; a recording of an
// earlier run (seen before, or never seen but older) is a replay: ignored, counted apart.
TEST_F(RunMetricsTest, OnlyAGenuinelyNewPlantRunIsARestart) {
  run_ = 5;
  for (int64_t k = 0; k < 50; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  run_ = 6;  // the plant restarts: seq 0 again, 1 s later on the wall clock
  for (int64_t k = 0; k < 50; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0}, 1001000000 + 1000 * k);
  run_ = 5;  // run 5 replayed (its original wall times)
  for (int64_t k = 0; k < 30; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0});
  run_ = 4;  // a run never seen here, recorded before this one
  for (int64_t k = 0; k < 20; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0}, 900000000 + 1000 * k);
  run_ = 6;
  for (int64_t k = 50; k < 60; ++k) State(k, static_cast<double>(k), {0.1, 0.2}, {0.0, 0.0}, 1001000000 + 1000 * k);
  const nlohmann::json j = dut_.Summary(RunInfo{});
  EXPECT_EQ(j["messages"]["plant_restarts"], 1);
  EXPECT_EQ(j["messages"]["states_replayed"], 50);
  EXPECT_EQ(dut_.states_lost(), 0);
}

TEST_F(RunMetricsTest, CleanRunHasNoViolationsOrLoss) {
  for (int k = 0; k < 100; ++k) Tick(k);
  dut_.Finish();
  EXPECT_EQ(dut_.ticks(), 100);
  EXPECT_EQ(dut_.messages_lost(), 0);
  EXPECT_FALSE(dut_.diverged());
  for (const auto* v : {&dut_.position(), &dut_.velocity(), &dut_.acceleration(), &dut_.torque()}) {
    EXPECT_EQ(v->ticks, 0);
  }
  EXPECT_DOUBLE_EQ(dut_.duration_s(), 0.099);
  EXPECT_DOUBLE_EQ(dut_.ee_error_max_m(), 1e-5);
  EXPECT_NEAR(dut_.ee_error_rms_m(), 1e-5, 1e-18);
  EXPECT_EQ(dut_.max_abs_torque(), (std::vector<double>{1.0, 2.0}));
}

TEST_F(RunMetricsTest, PositionViolationsCountFirstTimeAndWorstExcess) {
  State(0, 0.0, {0.0, 0.0}, {0.0, 0.0});
  State(1, 1.0, {0.0, 2.3}, {0.0, 0.0});    // joint 1 past q_max by 0.3
  State(2, 2.0, {-1.1, 2.5}, {0.0, 0.0});   // joint 0 below q_min by 0.1, joint 1 by 0.5
  State(3, 3.0, {0.0, 2.1}, {0.0, 0.0});    // joint 1 by 0.1
  State(4, 4.0, {1.0, 2.0}, {0.0, 0.0});    // exactly at the limits: no violation
  const ViolationKind& p = dut_.position();
  EXPECT_EQ(p.ticks, 3);
  EXPECT_EQ(p.joints[0].count, 1);
  EXPECT_NEAR(p.joints[0].worst_excess, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(p.joints[0].first_time_s, 0.002);
  EXPECT_EQ(p.joints[1].count, 3);
  EXPECT_NEAR(p.joints[1].worst_excess, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(p.joints[1].first_time_s, 0.001);
}

TEST_F(RunMetricsTest, VelocityAndFiniteDifferenceAcceleration) {
  State(0, 0.0, {0.0, 0.0}, {0.0, 0.0});
  State(1, 10.0, {0.0, 0.0}, {0.05, 0.0});   // qdd = 5 rad/s^2: within 10
  State(2, 20.0, {0.0, 0.0}, {0.55, 0.0});   // qdd = 50: excess 40
  State(3, 30.0, {0.0, 0.0}, {1.25, -1.5});  // qd: joint0 excess 0.25, joint1 0.5; qdd0 = 70
  const ViolationKind& a = dut_.acceleration();
  EXPECT_EQ(a.ticks, 2);
  EXPECT_EQ(a.joints[0].count, 2);
  EXPECT_NEAR(a.joints[0].worst_excess, 60.0, 1e-9);
  EXPECT_DOUBLE_EQ(a.joints[0].first_time_s, 0.02);
  EXPECT_EQ(a.joints[1].count, 0);  // qdd_max = inf disables the check
  const ViolationKind& v = dut_.velocity();
  EXPECT_EQ(v.ticks, 1);
  EXPECT_NEAR(v.joints[0].worst_excess, 0.25, 1e-12);
  EXPECT_NEAR(v.joints[1].worst_excess, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(v.joints[1].first_time_s, 0.03);
}

TEST_F(RunMetricsTest, FirstStateHasNoAccelerationAndRepublishIsSkipped) {
  State(0, 0.0, {0.0, 0.0}, {0.9, 0.0});
  State(0, 0.0, {0.0, 0.0}, {0.9, 0.0});     // republished
  State(1, 1.0, {0.0, 0.0}, {0.905, 0.0});   // qdd = 5
  EXPECT_EQ(dut_.acceleration().ticks, 0);
  EXPECT_EQ(dut_.states_received(), 3);
  EXPECT_EQ(dut_.messages_lost(), 0);
}

TEST_F(RunMetricsTest, TorqueViolationIsDatedWithTheAnsweredState) {
  State(0, 0.0, {0.0, 0.0}, {0.0, 0.0});
  State(1, 1.0, {0.0, 0.0}, {0.0, 0.0});
  Command(0, 1, {-6.5, 10.0});
  Command(1, 1, {5.0, 51.0});
  const ViolationKind& t = dut_.torque();
  EXPECT_EQ(t.ticks, 2);
  EXPECT_EQ(t.joints[0].count, 1);
  EXPECT_NEAR(t.joints[0].worst_excess, 1.5, 1e-12);
  EXPECT_DOUBLE_EQ(t.joints[0].first_time_s, 0.001);
  EXPECT_EQ(t.joints[1].count, 1);
  EXPECT_EQ(dut_.max_abs_torque(), (std::vector<double>{6.5, 51.0}));
}

TEST_F(RunMetricsTest, LostMessagesFromSequenceGaps) {
  for (int64_t s : {0, 1, 2, 5, 6, 10}) State(s, static_cast<double>(s), {0, 0}, {0, 0});  // 2 + 3 lost
  for (int64_t c : {0, 1, 3, 4}) Command(c, 5, {0, 0});                                   // 1 lost
  Command(0, 6, {0, 0}, -1, 8);  // new session: restarts numbering, nothing lost
  Command(1, 6, {0, 0}, -1, 8);
  Command(1, 6, {0, 0}, -1, 8);  // re-sent: not lost, not a tick
  EXPECT_EQ(dut_.states_lost(), 5);
  EXPECT_EQ(dut_.commands_lost(), 1);
  EXPECT_EQ(dut_.messages_lost(), 6);
  const auto j = dut_.Summary({});
  EXPECT_EQ(j["messages_lost"], 6);
  EXPECT_EQ(j["messages"]["command_sessions"], 2);
  EXPECT_EQ(j["messages"]["commands_repeated_or_out_of_order"], 1);
  EXPECT_EQ(dut_.ticks(), 6);
}

TEST_F(RunMetricsTest, StatusGapsAreReportedSeparately) {
  for (int64_t c : {0, 1, 4}) Status(c, c, 0.0);
  EXPECT_EQ(dut_.statuses_lost(), 2);
  EXPECT_EQ(dut_.messages_lost(), 0);
}

TEST_F(RunMetricsTest, ResentCommandAndStatusAreNotNewTicks) {
  std::vector<TickRow> rows;
  dut_.SetRowSink([&](const TickRow& r) { rows.push_back(r); });
  Tick(0);
  State(1, 1.0, {0.1, 0.2}, {0, 0});
  Command(1, 1, {1.0, 2.0});
  Status(1, 1, 1e-5, 500.0);
  State(1, 1.0, {0.1, 0.2}, {0, 0});  // re-published state ...
  Command(1, 1, {1.0, 2.0});          // ... answered with the last command again
  Status(1, 1, 0.5, 9000.0);          // (and its status): ignored
  Tick(2);
  dut_.Finish();
  EXPECT_EQ(dut_.ticks(), 3);
  EXPECT_EQ(rows.size(), 3u);
  EXPECT_FALSE(dut_.diverged());
  const auto j = dut_.Summary({});
  EXPECT_DOUBLE_EQ(j["timing_us"]["compute"]["max"].get<double>(), 500.0);
  EXPECT_EQ(j["messages"]["statuses_repeated"], 1);
  EXPECT_EQ(j["messages_lost"], 0);
}

// The summaries' percentiles (common/stats/histogram.h): nearest rank, exact on integers < 256,
// NaN/Inf rejected.
TEST(Percentiles, NearestRank) {
  auto summary = [](const std::vector<double>& v) {
    stats::Histogram h;
    for (double x : v) h.Add(x);
    return h.Summarize();
  };
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  stats::HistogramSummary p = summary(v);
  EXPECT_EQ(p.count, 100);
  EXPECT_DOUBLE_EQ(p.p50, 50.0);
  EXPECT_DOUBLE_EQ(p.p99, 99.0);
  EXPECT_DOUBLE_EQ(p.max, 100.0);

  p = summary({3.0, kNaN, 1.0, kInf, 2.0});
  EXPECT_EQ(p.count, 3);
  EXPECT_DOUBLE_EQ(p.p50, 2.0);
  EXPECT_DOUBLE_EQ(p.p99, 3.0);
  EXPECT_DOUBLE_EQ(p.max, 3.0);

  p = summary({7.0});
  EXPECT_DOUBLE_EQ(p.p50, 7.0);
  EXPECT_DOUBLE_EQ(p.p99, 7.0);
  EXPECT_EQ(summary({}).count, 0);
}

TEST_F(RunMetricsTest, TimingFromWallClockAndStatus) {
  // Commands every 1000 us except one late by 500 us; latency 150 us except one at 400 us.
  int64_t wall = 2000000000;
  for (int k = 0; k < 200; ++k) {
    State(k, k, {0, 0}, {0, 0}, wall);
    const int64_t cmd_wall = wall + (k == 100 ? 400 : 150);
    Command(k, k, {0, 0}, cmd_wall);
    Status(k, k, 0.0, 100.0 + k, 40.0 + k, k < 190 ? "solved" : "max_iterations", k);
    wall += 1000;
  }
  dut_.Finish();
  const auto j = dut_.Summary({"paper", "", "lockstep", 1000.0, true});
  const auto& t = j["timing_us"];
  EXPECT_DOUBLE_EQ(t["latency"]["p50"].get<double>(), 150.0);
  EXPECT_DOUBLE_EQ(t["latency"]["max"].get<double>(), 400.0);
  // Periods: 199 values, 1000 except 1250 (into tick 100) and 750 (out of it).
  EXPECT_DOUBLE_EQ(t["period"]["p50"].get<double>(), 1000.0);
  EXPECT_DOUBLE_EQ(t["period"]["max"].get<double>(), 1250.0);
  EXPECT_DOUBLE_EQ(j["period_jitter_us"]["max"].get<double>(), 250.0);
  EXPECT_DOUBLE_EQ(t["compute"]["max"].get<double>(), 299.0);
  EXPECT_DOUBLE_EQ(t["compute"]["p50"].get<double>(), 199.0);  // 100..299, rank 100
  EXPECT_DOUBLE_EQ(t["solve"]["p99"].get<double>(), 237.0);    // 40..239, rank 198
  EXPECT_EQ(j["solver_status_counts"]["solved"], 190);
  EXPECT_EQ(j["solver_status_counts"]["max_iterations"], 10);
  EXPECT_DOUBLE_EQ(j["solver_iterations"]["max"].get<double>(), 199.0);
  EXPECT_EQ(j["scheme"], "mtn");  // taken from the statuses
  EXPECT_EQ(j["scenario"], "paper");
  EXPECT_TRUE(j["completed"].get<bool>());
}

TEST_F(RunMetricsTest, DivergenceOnVelocityRecordsTheFirstTime) {
  Tick(0);
  State(1, 1.0, {0.0, 0.0}, {2.9, 0.0});  // past the limit but below 3x
  EXPECT_FALSE(dut_.diverged());
  State(2, 2.0, {0.0, 0.0}, {3.5, 0.0});
  State(3, 3.0, {0.0, 0.0}, {9.0, 0.0});
  EXPECT_TRUE(dut_.diverged());
  EXPECT_DOUBLE_EQ(dut_.divergence_time_s(), 0.002);
  const auto j = dut_.Summary({});
  EXPECT_TRUE(j["diverged"].get<bool>());
  EXPECT_DOUBLE_EQ(j["divergence_time_s"].get<double>(), 0.002);
  EXPECT_NE(j["divergence_reason"].get<std::string>().find("velocity of joint 0"), std::string::npos);
}

TEST_F(RunMetricsTest, DivergenceOnEndEffectorErrorAndTorque) {
  Tick(0);
  Tick(1, 0.05);
  EXPECT_FALSE(dut_.diverged());
  State(2, 2.0, {0, 0}, {0, 0});
  Status(2, 2, 0.2);
  EXPECT_TRUE(dut_.diverged());
  EXPECT_DOUBLE_EQ(dut_.divergence_time_s(), 0.002);

  RunMetrics other(TwoJointLimits());
  std::vector<double> q{0, 0}, tau{16.0, 0};
  StateView s;
  s.utime_us = 5000;
  s.num_joints = 2;
  s.q_rad = s.qd_rad_s = s.tau_nm = q.data();
  other.OnState(s, 0);
  CommandView c;
  c.num_joints = 2;
  c.tau_nm = tau.data();
  other.OnCommand(c, 0);
  EXPECT_TRUE(other.diverged());
  EXPECT_DOUBLE_EQ(other.divergence_time_s(), 0.005);
}

TEST_F(RunMetricsTest, NonFiniteStateRejectionMeansDivergence) {
  Tick(0);
  Tick(1);
  dut_.OnRejected(Channel::kState, RejectReason::kDecode);
  EXPECT_FALSE(dut_.diverged());
  dut_.OnRejected(Channel::kState, RejectReason::kNonFinite);
  EXPECT_TRUE(dut_.diverged());
  EXPECT_DOUBLE_EQ(dut_.divergence_time_s(), 0.001);
  EXPECT_EQ(dut_.rejected(Channel::kState), 2);
  const auto j = dut_.Summary({});
  EXPECT_EQ(j["rejected"]["state"]["non_finite"], 1);
  EXPECT_EQ(j["rejected"]["state"]["decode"], 1);
}

TEST(Checks, RejectReasons) {
  std::vector<double> ok{0.0, 1.0}, bad{0.0, kNaN};
  StateView s;
  s.num_joints = 2;
  s.q_rad = s.qd_rad_s = s.tau_nm = ok.data();
  EXPECT_EQ(wire::CheckFields(s), wire::ViewCheck::kOk);
  s.qd_rad_s = bad.data();
  EXPECT_EQ(wire::CheckFields(s), wire::ViewCheck::kNonFinite);
  CommandView c;
  c.num_joints = 2;
  c.tau_nm = bad.data();
  EXPECT_EQ(wire::CheckFields(c), wire::ViewCheck::kNonFinite);
  c.tau_nm = ok.data();
  EXPECT_EQ(wire::CheckFields(c), wire::ViewCheck::kOk);
  StatusView st;
  EXPECT_EQ(wire::CheckFields(st), wire::ViewCheck::kBadName);  // empty names: not from a controller
  st.scheme = "mtn";
  st.solver_status = "solved";
  EXPECT_EQ(wire::CheckFields(st), wire::ViewCheck::kOk);
  const std::string long_name(65, 'x');
  for (std::string_view bad_name : {std::string_view("mt\xffn"), std::string_view("a\nb"),
                                    std::string_view(long_name)}) {
    StatusView b = st;
    b.scheme = bad_name;
    EXPECT_EQ(wire::CheckFields(b), wire::ViewCheck::kBadName) << "scheme of " << bad_name.size() << " bytes";
    b = st;
    b.solver_status = bad_name;
    EXPECT_EQ(wire::CheckFields(b), wire::ViewCheck::kBadName);
  }
  st.kkt_residual = kInf;  // allowed: an infeasible solve may report it
  EXPECT_EQ(wire::CheckFields(st), wire::ViewCheck::kOk);
  st.ee_error_m = kNaN;
  EXPECT_EQ(wire::CheckFields(st), wire::ViewCheck::kNonFinite);
}

TEST(Checks, BadLimitsThrowWithTheField) {
  Limits l = TwoJointLimits();
  l.tau_max.pop_back();
  try {
    RunMetrics m(l);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected 2 tau_max values, got 1"), std::string::npos);
  }
  l = TwoJointLimits();
  l.q_min[0] = 3.0;
  EXPECT_THROW(RunMetrics{l}, std::invalid_argument);
  EXPECT_THROW(RunMetrics{Limits{}}, std::invalid_argument);
}

TEST_F(RunMetricsTest, RowsJoinCommandStatusAndState) {
  std::vector<TickRow> rows;
  dut_.SetRowSink([&](const TickRow& r) { rows.push_back(r); });
  State(0, 0.0, {0.1, 0.2}, {0.3, 0.4});
  Command(0, 0, {1.0, -1.0});
  EXPECT_TRUE(rows.empty());  // waits for the status
  Status(0, 0, 0.01, 120.0, 60.0, "solved", 12);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].command_seq, 0);
  EXPECT_EQ(rows[0].solver_status, "solved");
  EXPECT_EQ(rows[0].iterations, 12);
  EXPECT_DOUBLE_EQ(rows[0].compute_us, 120.0);
  EXPECT_DOUBLE_EQ(rows[0].latency_us, 150.0);
  EXPECT_EQ(rows[0].q, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(rows[0].tau_cmd, (std::vector<double>{1.0, -1.0}));
  State(1, 1.0, {0.1, 0.2}, {0.3, 0.4});
  Command(1, 1, {0.0, 0.0});  // its status is lost
  State(2, 2.0, {0.1, 0.2}, {0.3, 0.4});
  Command(2, 2, {0.0, 0.0});
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].command_seq, 1);
  EXPECT_TRUE(rows[1].solver_status.empty());
  EXPECT_TRUE(std::isnan(rows[1].compute_us));
  dut_.Finish();
  dut_.Finish();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].command_seq, 2);

  std::ostringstream os;
  WriteCsvHeader(os, 2);
  WriteCsvRow(os, rows[0]);
  WriteCsvRow(os, rows[1]);
  std::istringstream is(os.str());
  std::string header, r0, r1;
  std::getline(is, header);
  std::getline(is, r0);
  std::getline(is, r1);
  auto fields = [](const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; };
  EXPECT_EQ(fields(header), 14 + 4 * 2 + 3);  // ... and ref_x_m, ref_y_m, ref_z_m last
  EXPECT_EQ(fields(r0), fields(header));
  EXPECT_EQ(fields(r1), fields(header));
  EXPECT_EQ(header.rfind("t_s,controller_t_s,command_seq,state_seq,period_us,latency_us", 0), 0u);
  EXPECT_NE(header.find("tau_cmd1_nm"), std::string::npos);
  EXPECT_NE(header.find(",ref_x_m,ref_y_m,ref_z_m"), std::string::npos);
  EXPECT_EQ(r0.rfind("0,0,0,0,,150,120,60,12,solved,", 0), 0u) << r0;
}

TEST_F(RunMetricsTest, SummaryHasEveryRequiredKey) {
  for (int k = 0; k < 10; ++k) Tick(k);
  const auto j = dut_.Summary({"scenarios/paper.toml", "mtn", "lockstep", 1000.0, true});
  for (const char* key :
       {"scenario", "scheme", "mode", "rate_hz", "duration_s", "ticks", "completed", "ee_error_max_m",
        "ee_error_rms_m", "limit_violations", "max_abs_torque_nm", "diverged", "divergence_time_s",
        "deadline_misses", "messages_lost", "timing_us", "solver_status_counts", "solver_iterations",
        "kkt_residual_max", "limit_details"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* k : {"position", "velocity", "acceleration", "torque"}) {
    EXPECT_TRUE(j["limit_violations"][k].is_number_integer()) << k;
    EXPECT_EQ(j["limit_details"][k].size(), 2u) << k;
  }
  for (const char* k : {"period", "latency", "compute", "solve"}) {
    for (const char* p : {"p50", "p99", "max"}) EXPECT_TRUE(j["timing_us"][k][p].is_number()) << k << p;
  }
  EXPECT_EQ(j["ticks"], 10);
  EXPECT_EQ(j["max_abs_torque_nm"].size(), 2u);
  EXPECT_TRUE(j["divergence_time_s"].is_null());
  EXPECT_DOUBLE_EQ(j["kkt_residual_max"].get<double>(), 1e-9);
}

TEST_F(RunMetricsTest, SameInputsGiveIdenticalSummaries) {
  RunMetrics other(TwoJointLimits());
  for (int k = 0; k < 50; ++k) Tick(k, 1e-6 * k);
  std::swap(dut_, other);
  for (int k = 0; k < 50; ++k) Tick(k, 1e-6 * k);
  EXPECT_EQ(dut_.Summary({}).dump(), other.Summary({}).dump());
}

TEST_F(RunMetricsTest, PerMessageCallsDoNotAllocate) {
  TickRow last;
  last.q.reserve(2);
  dut_.SetRowSink([&](const TickRow& r) { last.command_seq = r.command_seq; });
  // Warm-up: the first status of each solver_status string inserts into a map.
  Tick(0);
  State(1, 1.0, {0.1, 0.2}, {0.0, 0.0});
  Command(1, 1, {1.0, 2.0});
  Status(1, 1, 0.0, 1.0, 1.0, "max_iterations");
  std::vector<double> q{0.1, 0.2}, qd{0.0, 0.0}, tau{1.0, 2.0};
  lvi::test::ArmAllocCounter(true);
  for (int k = 2; k < 2000; ++k) {
    StateView s;
    s.utime_us = 1000 * k;
    s.seq = k;
    s.publish_wall_utime_us = 1000000 + 1000 * k;
    s.num_joints = 2;
    s.q_rad = q.data();
    s.qd_rad_s = qd.data();
    s.tau_nm = tau.data();
    dut_.OnState(s, 0);
    CommandView c;
    c.utime_us = 1000 * k;
    c.seq = k;
    c.state_seq = k;
    c.session_id = 7;
    c.publish_wall_utime_us = s.publish_wall_utime_us + 100;
    c.num_joints = 2;
    c.tau_nm = tau.data();
    dut_.OnCommand(c, 0);
    StatusView st;
    st.command_seq = k;
    st.state_seq = k;
    st.session_id = 7;
    st.solver_status = (k % 2) ? "solved" : "max_iterations";
    st.scheme = "mtn";
    dut_.OnStatus(st, 0);
  }
  lvi::test::ArmAllocCounter(false);
  EXPECT_EQ(lvi::test::AllocCount(), 0);
  EXPECT_EQ(last.command_seq, 1999);
}

}  // namespace
}  // namespace lvi::tools
