// Deterministic replay with the in-process simulator's direct transport (controller core +
// Bullet plant core, the messages built by the real encoders): a recorded run replayed into a
// fresh controller gives bit-identical commands, and two runs give byte-identical logs.
#include <unistd.h>

#include <cmath>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "tests/integration/log_util.h"
#include "sim/sim_runner.h"

namespace lvi::tools {
namespace {

namespace fs = std::filesystem;
using lvi::testing::Event;
using lvi::testing::ReadBytes;
using lvi::testing::ReadLog;
using lvi::testing::Replay;
using lvi::testing::ReplayResult;

control::Scenario Paper(const std::string& scheme) {
  control::Scenario s = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  s.scheme = scheme;
  return s;
}

class SimReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = fs::temp_directory_path() / ("lvi_sim_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& f) const { return (dir_ / f).string(); }

  fs::path dir_;
};

TEST_F(SimReplayTest, TwoRunsWithoutTimingGiveByteIdenticalLogsAndCsv) {
  SimSettings s;
  s.measure_timing = false;  // no clock in the loop: every byte is a function of the inputs
  s.event_log_path = Path("a.lcmlog");
  s.csv_path = Path("a.csv");
  const SimResult a = RunSim(Paper("mtn"), s);
  s.event_log_path = Path("b.lcmlog");
  s.csv_path = Path("b.csv");
  const SimResult b = RunSim(Paper("mtn"), s);

  const auto la = ReadBytes(Path("a.lcmlog")), lb = ReadBytes(Path("b.lcmlog"));
  ASSERT_GT(la.size(), 1000u);
  EXPECT_TRUE(la == lb) << "event logs differ (" << la.size() << " vs " << lb.size() << " bytes)";
  const auto ca = ReadBytes(Path("a.csv")), cb = ReadBytes(Path("b.csv"));
  ASSERT_GT(ca.size(), 1000u);
  EXPECT_TRUE(ca == cb) << "CSV files differ";
  // 10.5 s at 1 kHz: the controller's hello, 10500 states answered + the final state, 3
  // messages per tick.
  EXPECT_EQ(a.ticks, 10500);
  EXPECT_EQ(ReadLog(Path("a.lcmlog")).size(), 3u * 10500u + 3u);  // + state 0 before the hello
  nlohmann::json ja = a.summary, jb = b.summary;
  ja.erase("sim");
  jb.erase("sim");
  EXPECT_EQ(ja.dump(), jb.dump());
}

// Replaying the recorded states (with the wall-clock timing on, as lvi_sim runs by default)
// into a fresh controller core gives the recorded torques to the bit, for every QP scheme.
class SimReplaySchemeTest : public SimReplayTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(SimReplaySchemeTest, ReplayedStatesGiveBitIdenticalCommands) {
  SimSettings s;
  s.event_log_path = Path("run.lcmlog");
  const SimResult run = RunSim(Paper(GetParam()), s);
  const std::vector<Event> events = ReadLog(s.event_log_path);
  ASSERT_EQ(events.size(), static_cast<size_t>(3 * run.ticks + 3));  // + state 0, the hello, state 0 again

  control::Controller fresh(Paper(GetParam()));
  const ReplayResult r = Replay(events, fresh);
  EXPECT_EQ(r.states, run.ticks + 1);  // the final state is replayed too (its command is not logged)
  EXPECT_EQ(r.commands_compared, run.ticks);
  EXPECT_EQ(r.unanswered_commands, 0);
  EXPECT_EQ(r.tau_mismatches, 0) << "first at state seq " << r.first_mismatch_seq;
  EXPECT_EQ(r.status_mismatches, 0);
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, SimReplaySchemeTest,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

// Negative controls: the comparison sees a one-ulp change of one state, and a different scheme.
TEST_F(SimReplayTest, ReplayDetectsAOneUlpChangeInOneState) {
  SimSettings s;
  s.stop_time = 1.0;
  s.event_log_path = Path("run.lcmlog");
  RunSim(Paper("mtn"), s);
  const std::vector<Event> events = ReadLog(s.event_log_path);
  control::Controller fresh(Paper("mtn"));
  const ReplayResult r = Replay(events, fresh, [](lvi::joint_state_t& m) {
    if (m.seq == 500) m.q[1] = std::nextafter(m.q[1], 10.0);
  });
  EXPECT_EQ(r.commands_compared, 1000);
  EXPECT_GE(r.tau_mismatches, 1);
  EXPECT_EQ(r.first_mismatch_seq, 500);

  control::Controller other(Paper("man"));
  const ReplayResult r2 = Replay(events, other);
  EXPECT_GT(r2.tau_mismatches, 0);
}

TEST_F(SimReplayTest, SummaryHasTheLoggerKeysAndModeSim) {
  SimSettings s;
  s.stop_time = 0.5;
  s.scheme = "mvn";
  s.rate_hz = 500.0;
  const SimResult r = RunSim(Paper("mtn"), s);
  const nlohmann::json& j = r.summary;
  for (const char* k : {"scenario", "scheme", "mode", "rate_hz", "duration_s", "ticks", "completed",
                        "ee_error_max_m", "ee_error_rms_m", "limit_violations", "max_abs_torque_nm",
                        "diverged", "divergence_time_s", "deadline_misses", "messages_lost", "timing_us",
                        "solver_status_counts", "solver_iterations", "kkt_residual_max"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  for (const char* k : {"position", "velocity", "acceleration", "torque"}) {
    EXPECT_TRUE(j["limit_violations"].contains(k)) << k;
  }
  for (const char* k : {"period", "latency", "compute", "solve"}) {
    ASSERT_TRUE(j["timing_us"].contains(k)) << k;
    for (const char* p : {"p50", "p99", "max"}) EXPECT_TRUE(j["timing_us"][k].contains(p)) << k << "." << p;
  }
  EXPECT_EQ(j["mode"], "sim");
  EXPECT_EQ(j["scenario"], "paper");
  EXPECT_EQ(j["scheme"], "mvn");
  EXPECT_EQ(j["rate_hz"].get<double>(), 500.0);
  EXPECT_EQ(j["ticks"].get<int64_t>(), 250);
  EXPECT_EQ(j["max_abs_torque_nm"].size(), 6u);
  EXPECT_TRUE(j["completed"].get<bool>());
  EXPECT_EQ(j["messages_lost"].get<int64_t>(), 0);
  EXPECT_EQ(j["sim"]["transport"], "direct");
}

TEST_F(SimReplayTest, BadSettingsThrowBeforeTheLoop) {
  SimSettings s;
  s.scheme = "nope";
  EXPECT_THROW(RunSim(Paper("mtn"), s), std::invalid_argument);
  s = SimSettings();
  s.rate_hz = 0.5;
  EXPECT_THROW(RunSim(Paper("mtn"), s), std::invalid_argument);
  s = SimSettings();
  s.stop_time = -1.0;
  EXPECT_THROW(RunSim(Paper("mtn"), s), std::invalid_argument);
  s = SimSettings();
  s.session_id = 0;
  EXPECT_THROW(RunSim(Paper("mtn"), s), std::invalid_argument);
  s = SimSettings();
  s.event_log_path = Path("no/such/dir/x.lcmlog");
  EXPECT_THROW(RunSim(Paper("mtn"), s), std::runtime_error);
  control::Scenario bad = Paper("mtn");
  bad.q0.pop_back();
  EXPECT_ANY_THROW(RunSim(bad, SimSettings()));
  EXPECT_THROW(ParseSimTransport("udp"), std::invalid_argument);
}

}  // namespace
}  // namespace lvi::tools
