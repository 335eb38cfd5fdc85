#pragma once
// Configuration of lvi_plant: a TOML file (config/plant.toml documents every key) and flags.
// Flags override the file; the file overrides the defaults of PlantSettings, FilterSettings
// and LoopSettings. Errors throw ConfigError with one line naming the key or flag and what was
// expected; lvi_plant prints it and exits with status 2.

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_loop.h"

namespace lvi::plant {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlantConfig {
  std::string urdf;                 // empty = paths::DefaultUrdf() (the PUMA560 of the data directory)
  std::string lcm_url;              // empty = LCM_DEFAULT_URL or LCM's default
  // --transport: "auto" (udpm:// URLs: common/transport/udpm_bus.h; others: the LCM library),
  // "udpm" (refuses any other URL), "lcm" (the LCM library for every URL: the fallback).
  std::string transport = "auto";
  std::string key_file;             // --key-file (or LVI_KEY_FILE): message-authentication key
  bool insecure = false;            // --insecure: no key, nothing signed or verified
  // --mlockall: lock all memory and prefault the stack before the loop (common/loop/
  // memory_lock.h); refused by the kernel -> a one-line warning, the plant runs pageable.
  bool lock_memory = false;
  // --cpu-latency-us: hold the kernel's PM QoS CPU-latency request at this many us through the
  // loop (common/loop/cpu_latency.h; 0 .. kCpuLatencyMaxUs); -1 (the default): none. Refused by
  // the kernel -> a one-line warning, none held (summary key "cpu_latency_request_us" -1).
  int cpu_latency_us = -1;
  PlantSettings plant;
  FilterSettings filter;
  LoopSettings loop;
  Eigen::VectorXd q0;               // rad; empty = the paper's start (0, pi/4, -5pi/6, 0, 0, 0)
  Eigen::VectorXd qd0;              // rad/s; empty = zeros
};

// Reads a TOML file into cfg (only the keys present). Unknown keys are errors.
void LoadConfigFile(const std::string& path, PlantConfig& cfg);
void LoadConfigString(const std::string& toml_text, const std::string& label, PlantConfig& cfg);

// Parses the command line. Returns true to run, false if --help was printed (exit 0).
bool ParseCommandLine(int argc, char** argv, PlantConfig& cfg);

// The URDF path to load: cfg.urdf (a relative one found as paths::ResolveData does: the working
// directory, then the data directory), or paths::DefaultUrdf() when empty.
std::string UrdfPath(const PlantConfig& cfg);

}  // namespace lvi::plant
