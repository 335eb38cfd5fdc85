// The closed loop through the LCM adapters over memq://: the plant's own lockstep loop
// (plant::RunPlantLoop + PlantLcmAdapter + CommandFilter + BulletPlant) and the controller
// (StateDecoder -> Controller::Step -> ToLcm) on one lcm::LCM("memq://"), recorded by the
// logger core (Logger -> event log, RunMetrics -> summary).
//
//   * every QP scheme on the paper scenario: EE error max <= 1e-4 m over the whole task
//     (10 s + 0.5 s hold) and zero hard-limit violations (position, velocity, acceleration,
//     torque, against the URDF limits);
//   * two lockstep runs give identical logs apart from the wall-clock fields (log_util.h);
//   * the recorded lockstep log replays into a fresh controller with bit-identical torques;
//   * the direct transport of lvi_sim produces exactly the messages of the memq lockstep path.
#include <unistd.h>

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
using lvi::testing::ReadLog;
using lvi::testing::Replay;
using lvi::testing::ReplayResult;
using lvi::testing::WithoutWallClock;

control::Scenario Paper(const std::string& scheme) {
  control::Scenario s = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  s.scheme = scheme;
  return s;
}

class MemqTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!SimTransportAvailable(SimTransport::kMemq)) {
      GTEST_SKIP() << "this build has no lvi_plant_lcm (plant adapter and loops): memq transport disabled";
    }
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = fs::temp_directory_path() / ("lvi_memq_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string Path(const std::string& f) const { return (dir_ / f).string(); }
  static SimSettings Memq() {
    SimSettings s;
    s.transport = SimTransport::kMemq;
    s.wall_timeout = 120.0;  // a hung loop fails the test instead of blocking ctest
    return s;
  }

  fs::path dir_;
};

// Compares two logs event by event, ignoring the wall-clock fields and event timestamps.
// Returns the index of the first difference, or -1.
int64_t FirstDifference(const std::vector<Event>& a, const std::vector<Event>& b, std::string* what) {
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    if (a[i].channel != b[i].channel) {
      *what = "channel " + a[i].channel + " vs " + b[i].channel;
      return static_cast<int64_t>(i);
    }
    if (WithoutWallClock(a[i]) != WithoutWallClock(b[i])) {
      *what = "payload on " + a[i].channel;
      return static_cast<int64_t>(i);
    }
  }
  if (a.size() != b.size()) {
    *what = "length " + std::to_string(a.size()) + " vs " + std::to_string(b.size());
    return static_cast<int64_t>(n);
  }
  return -1;
}

class MemqSchemeTest : public MemqTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(MemqSchemeTest, PaperTaskWithinOneTenthMillimetreAndNoHardLimitViolation) {
  const SimResult r = RunSim(Paper(GetParam()), Memq());
  const nlohmann::json& j = r.summary;
  std::printf("[ memq ] %s\n", SummaryLine(j).c_str());
  RecordProperty("ee_error_max_m", std::to_string(j["ee_error_max_m"].get<double>()));
  EXPECT_EQ(j["sim"]["transport"], "memq");
  EXPECT_EQ(r.planned_steps, 10500);
  EXPECT_EQ(r.plant_steps, 10500);
  EXPECT_EQ(j["ticks"].get<int64_t>(), 10500);
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(j["diverged"].get<bool>()) << j["divergence_reason"];
  EXPECT_LE(j["ee_error_max_m"].get<double>(), 1e-4);
  EXPECT_EQ(j["limit_violations"]["position"].get<int64_t>(), 0);
  EXPECT_EQ(j["limit_violations"]["velocity"].get<int64_t>(), 0);
  EXPECT_EQ(j["limit_violations"]["acceleration"].get<int64_t>(), 0);
  EXPECT_EQ(j["limit_violations"]["torque"].get<int64_t>(), 0);
  EXPECT_EQ(j["messages_lost"].get<int64_t>(), 0);
  EXPECT_EQ(r.handler_errors, 0);
  EXPECT_EQ(r.plant_rejected_commands, 0);
  // One: state 0, published before the plant heard the controller's hello (docs/SECURITY.md).
  EXPECT_EQ(r.controller_rejected_states, 1);
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, MemqSchemeTest, ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

TEST_F(MemqTest, TwoLockstepRunsGiveIdenticalLogsApartFromWallClockFields) {
  SimSettings s = Memq();
  s.stop_time = 3.0;
  s.event_log_path = Path("a.lcmlog");
  RunSim(Paper("mtn"), s);
  s.event_log_path = Path("b.lcmlog");
  RunSim(Paper("mtn"), s);
  const auto a = ReadLog(Path("a.lcmlog")), b = ReadLog(Path("b.lcmlog"));
  ASSERT_EQ(a.size(), 3u * 3000u + 1u + 2u);  // + the hello and state 0 re-published answering it
  std::string what;
  const int64_t at = FirstDifference(a, b, &what);
  EXPECT_EQ(at, -1) << "first difference at event " << at << ": " << what;
  // The comparison is not blind: the wall-clock fields do differ, and a changed payload is seen.
  bool wall_differs = false;
  for (size_t i = 0; i < a.size() && !wall_differs; ++i) wall_differs = a[i].data != b[i].data;
  EXPECT_TRUE(wall_differs) << "expected the wall-clock stamps of two runs to differ";
  auto c = b;
  c[1234].data[c[1234].data.size() - 1] ^= 1;
  EXPECT_EQ(FirstDifference(a, c, &what), 1234);
}

TEST_F(MemqTest, LockstepLogReplaysIntoAFreshControllerBitForBit) {
  SimSettings s = Memq();
  s.event_log_path = Path("run.lcmlog");
  const SimResult run = RunSim(Paper("mtn"), s);
  const auto events = ReadLog(s.event_log_path);
  ASSERT_EQ(events.size(), static_cast<size_t>(3 * run.ticks + 1 + 2));  // + hello, state 0 again
  control::Controller fresh(Paper("mtn"));
  const ReplayResult r = Replay(events, fresh);
  EXPECT_EQ(r.commands_compared, run.ticks);
  EXPECT_EQ(r.unanswered_commands, 0);
  EXPECT_EQ(r.tau_mismatches, 0) << "first at state seq " << r.first_mismatch_seq;
  EXPECT_EQ(r.status_mismatches, 0);
}

// The plant's lockstep re-publication path (a state re-sent after republish_timeout without an
// answer; the controller re-sends its last command, which the plant drops as a duplicate) does
// not change the physics: with a tiny timeout, forcing re-publications, the accepted states and
// commands are those of an undisturbed run.
TEST_F(MemqTest, RepublishedStatesDoNotChangeTheRun) {
  SimSettings calm = Memq();
  calm.stop_time = 0.3;
  calm.event_log_path = Path("calm.lcmlog");
  RunSim(Paper("mvn"), calm);
  SimSettings storm = calm;
  // Shorter than one controller tick (~30 us), so most states are re-published at least once;
  // the loop still handles between re-publications. The wall guard bounds the test.
  storm.republish_timeout = 2e-5;
  storm.wall_timeout = 60.0;
  storm.event_log_path = Path("storm.lcmlog");
  const SimResult r = RunSim(Paper("mvn"), storm);
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.ticks, 300);
  EXPECT_GT(r.summary["messages"]["states_republished"].get<int64_t>(), 0) << "no re-publication forced";
  EXPECT_EQ(r.summary["messages_lost"].get<int64_t>(), 0);
  // Keep only first publications of each state and accepted commands (first per seq).
  auto essential = [](const std::vector<Event>& events) {
    std::vector<Event> out;
    int64_t last_state = -1, last_cmd = -1, last_status = -1;
    for (const Event& e : events) {
      int64_t seq = -1, *last = nullptr;
      if (e.channel == lvi::kStateChannel) {
        lvi::joint_state_t m{};
        if (lvi::testing::Decode(e, m)) seq = m.seq;
        last = &last_state;
      } else if (e.channel == lvi::kCommandChannel) {
        lvi::joint_command_t m{};
        if (lvi::testing::Decode(e, m)) seq = m.seq;
        last = &last_cmd;
      } else if (e.channel == lvi::kStatusChannel) {
        lvi::control_status_t m{};
        if (lvi::testing::Decode(e, m)) seq = m.command_seq;
        last = &last_status;
      }
      if (last == nullptr || seq <= *last) continue;
      *last = seq;
      out.push_back(e);
    }
    return out;
  };
  const auto a = essential(ReadLog(calm.event_log_path));
  const auto b = essential(ReadLog(storm.event_log_path));
  ASSERT_EQ(a.size(), 3u * 300u + 1u);  // (the hello and state 0's re-publication are not essential)
  // States differ only in flags (FLAG_COMMAND_REJECTED after a dropped duplicate) and wall
  // time, so compare the physics fields of states and the full commands.
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].channel, b[i].channel) << i;
    if (a[i].channel == lvi::kStateChannel) {
      lvi::joint_state_t x{}, y{};
      ASSERT_TRUE(lvi::testing::Decode(a[i], x) && lvi::testing::Decode(b[i], y));
      EXPECT_TRUE(lvi::testing::SameBits(x.q, y.q) && lvi::testing::SameBits(x.qd, y.qd) &&
                  lvi::testing::SameBits(x.tau, y.tau) && x.utime == y.utime)
          << "state " << x.seq;
    } else if (a[i].channel == lvi::kCommandChannel) {
      EXPECT_TRUE(WithoutWallClock(a[i]) == WithoutWallClock(b[i])) << "command event " << i;
    }
  }
}

TEST_F(MemqTest, DirectTransportProducesTheMessagesOfTheMemqLockstepPath) {
  for (const char* scheme : {"mtn", "mvn"}) {
    SimSettings m = Memq();
    m.stop_time = 3.0;
    m.event_log_path = Path(std::string("memq_") + scheme + ".lcmlog");
    RunSim(Paper(scheme), m);
    SimSettings d;
    d.stop_time = 3.0;
    d.event_log_path = Path(std::string("direct_") + scheme + ".lcmlog");
    RunSim(Paper(scheme), d);
    std::string what;
    const auto a = ReadLog(m.event_log_path), b = ReadLog(d.event_log_path);
    ASSERT_EQ(a.size(), 3u * 3000u + 1u + 2u) << scheme;  // + hello, state 0 again
    const int64_t at = FirstDifference(a, b, &what);
    EXPECT_EQ(at, -1) << scheme << ": first difference at event " << at << ": " << what;
  }
}

}  // namespace
}  // namespace lvi::tools
