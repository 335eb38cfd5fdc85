// End to end over UDP multicast: tools/launch.sh --netns runs lvi_logger, lvi_plant and
// lvi_controller inside a fresh network namespace (only loopback; torn down by launch.sh),
// in lockstep, for the paper scenario with MTN; the test asserts on the logger's summary JSON.
// It also compares the physics with lvi_sim_core's in-process run of the same scenario.
// Needs root (ip netns); skipped otherwise. ctest LABEL "netns".
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/sim_runner.h"

namespace {

namespace fs = std::filesystem;

TEST(LaunchNetns, LockstepPaperMtnOverMulticastInANamespace) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  for (const char* b : {"/tools/logger/lvi_logger", "/plant/lvi_plant", "/controller/main/lvi_controller"}) {
    ASSERT_TRUE(fs::exists(std::string(LVI_BINARY_DIR) + b)) << "missing binary " << LVI_BINARY_DIR << b;
  }
  const fs::path out = fs::temp_directory_path() / ("lvi_launch_netns_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd = std::string("'") + LVI_SOURCE_DIR + "/tools/launch.sh' --netns --mode lockstep" +
                          " --scenario '" + LVI_SOURCE_DIR + "/scenarios/paper.toml' --scheme mtn" +
                          " --quiet --timeout 300 --build '" + LVI_BINARY_DIR + "' --out '" + out.string() +
                          "' > '" + out.string() + ".stdout' 2>&1";
  const int st = std::system(cmd.c_str());
  const int rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream log(out.string() + ".stdout");
  std::stringstream ss;
  ss << log.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(rc, 0) << text;
  const fs::path summary = out / "summary.json";
  ASSERT_TRUE(fs::exists(summary)) << text;
  std::ifstream in(summary);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["mode"], "lockstep");
  EXPECT_EQ(j["scheme"], "mtn");
  EXPECT_TRUE(j["completed"].get<bool>());
  EXPECT_FALSE(j["diverged"].get<bool>());
  EXPECT_GE(j["ticks"].get<int64_t>(), 10000);
  EXPECT_LE(j["ee_error_max_m"].get<double>(), 1e-4);
  for (const char* k : {"position", "velocity", "acceleration", "torque"}) {
    EXPECT_EQ(j["limit_violations"][k].get<int64_t>(), 0) << k;
  }
  EXPECT_EQ(j["messages_lost"].get<int64_t>(), 0);
  // Three processes over UDP in lockstep compute the same physics as the in-process simulator:
  // the same worst EE error and per-joint torque maxima to the bit, the same violation counts.
  // (lvi_controller also answers the final state: one tick more than lvi_sim's 10500.)
  const lvi::tools::SimResult sim = lvi::tools::RunSimFile(LVI_SOURCE_DIR "/scenarios/paper.toml", [] {
    lvi::tools::SimSettings s;
    s.scheme = "mtn";
    return s;
  }());
  EXPECT_EQ(j["ticks"].get<int64_t>(), sim.ticks + 1);
  EXPECT_EQ(j["ee_error_max_m"].get<double>(), sim.summary["ee_error_max_m"].get<double>());
  EXPECT_EQ(j["max_abs_torque_nm"], sim.summary["max_abs_torque_nm"]);
  EXPECT_EQ(j["limit_violations"], sim.summary["limit_violations"]);
  // This run's namespace is gone afterwards (launch.sh tears it down). Only this run's: other
  // netns tests may be running in parallel with namespaces of their own.
  const std::string tag = "launch.sh: network namespace ";
  const auto at = text.find(tag);
  ASSERT_NE(at, std::string::npos) << "launch.sh did not name its namespace:\n" << text;
  const auto begin = at + tag.size();
  const std::string ns = text.substr(begin, text.find_first_of(" \n", begin) - begin);
  ASSERT_FALSE(ns.empty());
  const std::string check = "ip netns list | grep -q '^" + ns + "\\b'";
  EXPECT_EQ(std::system(check.c_str()), 256 * 1) << "namespace " << ns << " is left over";
  fs::remove_all(out);
  fs::remove(out.string() + ".stdout");
}

}  // namespace
