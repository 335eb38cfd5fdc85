#include "plant/plant_config.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace lvi::plant {
namespace {

TEST(PlantConfigTest, DefaultFileParsesToDefaults) {
  PlantConfig cfg;
  LoadConfigFile(std::string(LVI_SOURCE_DIR) + "/config/plant.toml", cfg);
  EXPECT_DOUBLE_EQ(cfg.plant.dt, 1e-3);
  EXPECT_EQ(cfg.plant.substeps, 1);
  EXPECT_TRUE(cfg.plant.rotor_inertia);
  EXPECT_FALSE(cfg.plant.friction);
  EXPECT_EQ(cfg.loop.mode, LoopMode::kLockstep);
  EXPECT_DOUBLE_EQ(cfg.filter.watchdog_timeout, 0.02);
  EXPECT_EQ(cfg.loop.state_channel, "LVI_STATE");
  ASSERT_EQ(cfg.q0.size(), 6);
  EXPECT_NEAR(cfg.q0[2], -2.6179938779914944, 1e-15);
}

TEST(PlantConfigTest, BadValuesNameTheKey) {
  PlantConfig cfg;
  auto message = [&](const std::string& text) {
    try {
      LoadConfigString(text, "t", cfg);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("[plant]\ndt = -1\n"), "config t: key 'plant.dt': expected a value > 0, got -1");
  EXPECT_EQ(message("[plant]\nsubsteps = 0\n"),
            "config t: key 'plant.substeps': expected an integer in [1, 10000], got 0");
  EXPECT_EQ(message("[plant]\ncolour = 1\n"), "config t: key 'plant.colour': unknown key");
  EXPECT_EQ(message("[loop]\nmode = \"fast\"\n"),
            "config t: key 'loop.mode': expected \"lockstep\" or \"realtime\", got \"fast\"");
  EXPECT_NE(message("[plant\n").find("config t:"), std::string::npos);
  EXPECT_EQ(message("[start]\nq = [1, \"a\"]\n"), "config t: key 'start.q[1]': expected a number, got string");
}

TEST(PlantConfigTest, FlagsOverride) {
  PlantConfig cfg;
  std::vector<std::string> args = {"lvi_plant", "--mode", "realtime", "--rate", "500",
                                   "--q0",      "0,0.5,-1,0,0,0", "--max-steps", "10",
                                   "--lcm-url", "memq://", "--friction", "--mlockall",
                                   "--cpu-latency-us", "5"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  ASSERT_TRUE(ParseCommandLine(static_cast<int>(argv.size()), argv.data(), cfg));
  EXPECT_EQ(cfg.loop.mode, LoopMode::kRealtime);
  EXPECT_DOUBLE_EQ(cfg.plant.dt, 0.002);
  EXPECT_EQ(cfg.loop.max_steps, 10);
  EXPECT_EQ(cfg.lcm_url, "memq://");
  EXPECT_TRUE(cfg.plant.friction);
  EXPECT_TRUE(cfg.lock_memory);
  EXPECT_FALSE(PlantConfig{}.lock_memory);  // pageable unless asked
  EXPECT_EQ(cfg.cpu_latency_us, 5);
  EXPECT_EQ(PlantConfig{}.cpu_latency_us, -1);  // no CPU-latency request unless asked
  ASSERT_EQ(cfg.q0.size(), 6);
  EXPECT_DOUBLE_EQ(cfg.q0[1], 0.5);
}

TEST(PlantConfigTest, BadFlagsThrow) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"p", "--mode", "x"}, {"p", "--dt", "0"}, {"p", "--q0", "1,a"},
        {"p", "--bogus"}, {"p", "--substeps", "0"}, {"p", "--config", "/nonexistent.toml"},
        {"p", "--cpu-latency-us", "-1"}, {"p", "--cpu-latency-us", "1000001"}, {"p", "--cpu-latency-us", "1e3"}}) {
    PlantConfig cfg;
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    for (auto& a : copy) argv.push_back(a.data());
    EXPECT_THROW(ParseCommandLine(static_cast<int>(argv.size()), argv.data(), cfg), ConfigError)
        << args[1];
  }
}

TEST(PlantConfigTest, SafeStopTable) {
  PlantConfig file;
  LoadConfigFile(std::string(LVI_SOURCE_DIR) + "/config/plant.toml", file);
  const SafeStopSettings defaults;
  EXPECT_EQ(file.loop.safe_stop.synchronized, defaults.synchronized);
  EXPECT_DOUBLE_EQ(file.loop.safe_stop.kp, defaults.kp);
  EXPECT_DOUBLE_EQ(file.loop.safe_stop.standstill_time, defaults.standstill_time);
  PlantConfig cfg;
  LoadConfigString("[safe_stop]\nsynchronized = true\ndecel_scale = 0.5\nkp = 100\nkd = 20\n"
                   "standstill_velocity = 0.002\nstandstill_time = 0.1\n", "t", cfg);
  EXPECT_TRUE(cfg.loop.safe_stop.synchronized);
  EXPECT_DOUBLE_EQ(cfg.loop.safe_stop.decel_scale, 0.5);
  EXPECT_DOUBLE_EQ(cfg.loop.safe_stop.kp, 100.0);
  EXPECT_DOUBLE_EQ(cfg.loop.safe_stop.kd, 20.0);
  EXPECT_DOUBLE_EQ(cfg.loop.safe_stop.standstill_velocity, 0.002);
  EXPECT_DOUBLE_EQ(cfg.loop.safe_stop.standstill_time, 0.1);
  auto message = [&](const std::string& text) {
    try {
      LoadConfigString(text, "t", cfg);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("[safe_stop]\ndecel_scale = 1.5\n"),
            "config t: key 'safe_stop.decel_scale': expected a value in (0, 1], got 1.5");
  EXPECT_EQ(message("[safe_stop]\nkp = -1\n"), "config t: key 'safe_stop.kp': expected a value >= 0, got -1");
  EXPECT_EQ(message("[safe_stop]\nbrake = 1\n"), "config t: key 'safe_stop.brake': unknown key");
  EXPECT_EQ(message("[watchdog]\nhold_damping = 10.0\n"),
            "config t: key 'watchdog.hold_damping': no longer used: the hold is the [safe_stop] table "
            "(docs/PLANT.md)");
}

}  // namespace
}  // namespace lvi::plant
