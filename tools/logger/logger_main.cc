// lvi_logger: records every LCM channel to an event log, a per-tick CSV and a summary JSON.
// This file owns the clock, the signals and the transport; the metrics are in run_metrics.
// See docs/RUNNING.md for the outputs and the definitions.
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>
#include <string>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "common/cli/signals.h"
#include "common/paths/paths.h"
#include "common/cli/run_main.h"
#include "common/clock/clock.h"
#include "common/transport/counters_json.h"
#include "common/transport/udpm_bus.h"
#include "model/arm_model.h"
#include "lvi/channels.h"
#include "metrics/logger.h"
#include "metrics/model_limits.h"
#include "metrics/run_metrics.h"

namespace {

std::atomic<bool> g_stop{false};  // lock-free: safe to set from the handler
void OnSignal(int) { g_stop.store(true); }

constexpr const char* kHostUrl = "udpm://239.255.76.67:7667?ttl=0";

// A udpm URL without recv_buf_size gets one: the kernel's default socket buffer (~200 KB)
// overflows when traffic comes in bursts (lockstep runs, lcm-logplayer). The kernel caps it
// at net.core.rmem_max.
std::string WithReceiveBuffer(const std::string& url, int64_t bytes) {
  if (bytes <= 0 || url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size=") != std::string::npos) {
    return url;
  }
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" + std::to_string(bytes);
}

struct Options {
  std::string lcm_url;
  std::string out_dir;
  std::string event_log, csv, summary;
  std::string urdf = lvi::paths::DefaultUrdf();
  double duration = 0.0;
  double idle_timeout = 2.0;
  double task_duration = 0.0;
  double progress = 1.0;
  std::string scenario, scheme, mode = "realtime";
  double rate = 0.0;
  int64_t recv_buf_size = 8 * 1024 * 1024;
  lvi::tools::LoggerSettings channels;
  lvi::tools::MetricsSettings metrics;
  bool quiet = false;
  bool lock_memory = false;
  std::string key_file;
  bool insecure = false;
  std::string transport = "auto";
  int64_t poll_us = 1000;  // udpm: read in batches every this many us (0: wait on the socket)
};

void PrintSummary(const nlohmann::json& j, std::ostream& os) {
  auto num = [](const nlohmann::json& v) { return v.is_null() ? std::string("n/a") : v.dump(); };
  const auto& lv = j["limit_violations"];
  const auto& t = j["timing_us"];
  os << "lvi_logger summary: scenario=" << j["scenario"].get<std::string>()
     << " scheme=" << j["scheme"].get<std::string>() << " mode=" << j["mode"].get<std::string>()
     << "\n  completed=" << (j["completed"].get<bool>() ? "yes" : "no")
     << " ticks=" << j["ticks"] << " duration_s=" << num(j["duration_s"])
     << "\n  ee_error_max_m=" << num(j["ee_error_max_m"]) << " ee_error_rms_m=" << num(j["ee_error_rms_m"])
     << "\n  violations: position=" << lv["position"] << " velocity=" << lv["velocity"]
     << " acceleration=" << lv["acceleration"] << " torque=" << lv["torque"]
     << " (foreign_session_commands=" << j["foreign_session_commands"]
     << " unauthenticated=" << j["unauthenticated_messages"] << ")"
     << "\n  diverged=" << (j["diverged"].get<bool>() ? "yes at t=" + num(j["divergence_time_s"]) + " s" : "no")
     << " deadline_misses=" << j["deadline_misses"] << " messages_lost=" << j["messages_lost"]
     << "\n  timing_us p50/p99/max: period " << num(t["period"]["p50"]) << "/" << num(t["period"]["p99"])
     << "/" << num(t["period"]["max"]) << ", latency " << num(t["latency"]["p50"]) << "/"
     << num(t["latency"]["p99"]) << "/" << num(t["latency"]["max"]) << ", compute "
     << num(t["compute"]["p50"]) << "/" << num(t["compute"]["p99"]) << "/" << num(t["compute"]["max"])
     << ", solve " << num(t["solve"]["p50"]) << "/" << num(t["solve"]["p99"]) << "/"
     << num(t["solve"]["max"]) << "\n  solver_status_counts=" << j["solver_status_counts"].dump()
     << " iterations p50/max=" << num(j["solver_iterations"]["p50"]) << "/"
     << num(j["solver_iterations"]["max"]) << " kkt_residual_max=" << num(j["kkt_residual_max"]) << "\n";
}

// The output paths: explicit flags win over --out DIR's defaults (creates DIR).
void ResolvePaths(const Options& o, lvi::tools::LoggerSettings& ls, std::string& summary_path) {
  namespace fs = std::filesystem;
  summary_path = o.summary;
  ls.event_log_path = o.event_log;
  ls.csv_path = o.csv;
  if (o.out_dir.empty()) return;
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw std::runtime_error("cannot create --out directory '" + o.out_dir + "': " + ec.message());
  if (ls.event_log_path.empty()) ls.event_log_path = (fs::path(o.out_dir) / "events.lcmlog").string();
  if (ls.csv_path.empty()) ls.csv_path = (fs::path(o.out_dir) / "ticks.csv").string();
  if (summary_path.empty()) summary_path = (fs::path(o.out_dir) / "summary.json").string();
}

std::string ResolveUrl(const Options& o) {
  std::string url = o.lcm_url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = (env != nullptr && *env != '\0') ? env : kHostUrl;
  }
  return WithReceiveBuffer(url, o.recv_buf_size);
}


// Handles messages until a signal, --duration or --idle-timeout; returns the end reason
// ("signal", "duration", "idle"). Flushes every 500 ms, prints progress lines.
// pump(timeout_ms) handles at most one message: > 0 handled, 0 none, < 0 a transport error.
template <class Pump>
std::string Record(const Options& o, const std::string& url, Pump&& pump,
                   lvi::tools::Logger& logger, const lvi::tools::RunMetrics& metrics) {
  using lvi::clock::MonotonicS;
  const double start = MonotonicS();
  double last_msg = start, last_flush = start, last_progress = start;
  int64_t seen = 0;
  while (!g_stop.load()) {
    const int r = pump(50);
    const double now = MonotonicS();
    if (r < 0 && !g_stop.load()) throw std::runtime_error("LCM handle failed on '" + url + "'");
    if (logger.messages_received() != seen) {
      seen = logger.messages_received();
      last_msg = now;
    }
    const double elapsed = now - start;
    if (o.duration > 0.0 && elapsed >= o.duration) return "duration";
    if (o.idle_timeout > 0.0 && seen > 0 && now - last_msg >= o.idle_timeout) return "idle";
    if (now - last_flush >= 0.5) {
      logger.Flush();
      last_flush = now;
    }
    if (!o.quiet && o.progress > 0.0 && now - last_progress >= o.progress) {
      last_progress = now;
      std::printf("lvi_logger: wall %.1f s  plant t=%.3f s  ticks=%lld  ee_error_max=%.3g m  lost=%lld%s\n",
                  elapsed, metrics.last_run_time_s(), static_cast<long long>(metrics.ticks()),
                  metrics.ee_error_max_m(), static_cast<long long>(metrics.messages_lost()),
                  metrics.diverged() ? "  DIVERGED" : "");
      std::fflush(stdout);
    }
  }
  return "signal";
}

nlohmann::json Summary(const Options& o, const std::string& url, const std::string& end_reason,
                       const lvi::tools::Logger& logger, const lvi::tools::RunMetrics& metrics,
                       bool secure, const lvi::transport::UdpmBus* bus) {
  lvi::tools::RunInfo info;
  info.scenario = o.scenario;
  info.scheme = o.scheme;
  info.mode = o.mode;
  info.rate_hz = o.rate;
  bool reached_end = end_reason != "signal";
  if (o.task_duration > 0.0) {
    const double slack = o.rate > 0.0 ? 1.5 / o.rate : 0.01;
    reached_end = metrics.last_controller_time_s() + slack >= o.task_duration;
  }
  info.completed = metrics.ticks() > 0 && !metrics.diverged() && reached_end;
  nlohmann::json j = metrics.Summary(info);
  j["end_reason"] = end_reason;
  j["task_duration_s"] = o.task_duration > 0.0 ? nlohmann::json(o.task_duration) : nlohmann::json(nullptr);
  nlohmann::json ch = nlohmann::json::object();
  for (const auto& [name, c] : logger.channels()) {
    ch[name] = {{"received", c.received}, {"rejected", c.rejected},
                {"unauthenticated", c.unauthenticated}, {"bytes", c.bytes}};
  }
  j["channels"] = ch;
  // The messages on the target channel (metrics/logger.h TargetTally), beside the controller's
  // own counts (lvi_controller's summary "targets"); "targets" itself is the statuses' view.
  const lvi::tools::TargetTally& tt = logger.targets();
  j["targets"]["messages"] = {{"received", tt.received},
                  {"accepted", tt.accepted},
                  {"with_rotation", tt.with_rotation},
                  {"unauthenticated", tt.unauthenticated},
                  {"malformed", tt.malformed},
                  {"rejected", {{"non_finite", tt.non_finite},
                                {"bad_limit", tt.bad_limit},
                                {"stale_session", tt.stale_session},
                                {"out_of_order", tt.out_of_order}}}};
  // Messages without a valid MAC on the lvi channels: recorded in the event log, kept out of
  // every metric above (docs/SECURITY.md).
  j["authenticated"] = secure;
  j["unauthenticated_messages"] = logger.auth().dropped();
  j["unauthenticated_by_reason"] = {{"too_short", logger.auth().too_short},
                                    {"unsigned", logger.auth().unsigned_mac},
                                    {"bad_mac", logger.auth().bad_mac},
                                    {"too_long", logger.auth().too_long}};
  // Commands / statuses of a session the plant was not applying (an impostor, a second
  // controller): logged, not in the metrics (see metrics/logger.h).
  j["foreign_session_commands"] = logger.foreign_session_commands();
  j["foreign_session_statuses"] = logger.foreign_session_statuses();
  j["logger"] = {{"lcm_url", url},
                 {"messages_received", logger.messages_received()},
                 {"handler_errors", logger.handler_errors()},
                 {"event_log_errors", logger.event_log_errors()},
                 {"transport", bus != nullptr ? "udpm" : "lcm"},
                 {"unverified_recorded_bytes", logger.unverified_recorded_bytes()},
                 {"unverified_not_recorded", logger.unverified_not_recorded()},
                 {"unverified_not_recorded_bytes", logger.unverified_not_recorded_bytes()}};
  if (bus != nullptr) j["transport"] = lvi::transport::CountersJson(bus->counters());
  return j;
}

int Run(const Options& o) {
  lvi::tools::LoggerSettings ls = o.channels;
  ls.auth = lvi::wire::Authenticator::FromOptions(o.key_file, o.insecure);
  std::string summary_path;
  ResolvePaths(o, ls, summary_path);
  lvi::tools::MetricsSettings ms = o.metrics;
  ms.rate_hz = o.rate;
  lvi::tools::RunMetrics metrics(lvi::tools::LimitsOf(lvi::model::LoadUrdfFile(o.urdf)), ms);
  const std::string url = ResolveUrl(o);
  // udpm:// on the own socket (common/transport/udpm_bus.h: every channel, no state per name,
  // fragments refused) unless --transport lcm; the LCM library for every other URL.
  const bool udpm = o.transport == "udpm" || (o.transport == "auto" && lvi::transport::IsUdpmUrl(url));
  if (!udpm && lvi::transport::IsSplitUrl(url)) throw std::runtime_error(lvi::transport::SplitNeedsUdpm(url));
  std::unique_ptr<lvi::transport::UdpmBus> bus;
  std::unique_ptr<lcm::LCM> lcm;
  std::unique_ptr<lvi::tools::Logger> logger_ptr;
  if (udpm) {
    // Every channel: under split=1 both ports (the commands' too).
    bus = std::make_unique<lvi::transport::UdpmBus>(url, std::vector<std::string>{}, true,
                                                    lvi::transport::UdpmBus::kMaxDatagramBytes, 0,
                                                    ls.command_channel);
    logger_ptr = std::make_unique<lvi::tools::Logger>(metrics, ls);
  } else {
    lcm = std::make_unique<lcm::LCM>(url);
    if (!lcm->good()) throw std::runtime_error("cannot open LCM at '" + url + "'");
    logger_ptr = std::make_unique<lvi::tools::Logger>(*lcm, metrics, ls);
  }
  lvi::tools::Logger& logger = *logger_ptr;
  std::string channel;  // reused: no allocation per message once the longest name was seen
  channel.reserve(lvi::transport::UdpmBus::kMaxChannelBytes + 1);
  auto pump = [&](int timeout_ms) -> int {
    if (!bus) return lcm->handleTimeout(timeout_ms);
    lvi::transport::Message m;
    using lvi::transport::RxResult;
    const int64_t now = lvi::clock::MonotonicNs();
    const int64_t until = now + int64_t{1000000} * timeout_ms;
    RxResult r = bus->Receive(o.poll_us > 0 ? 0 : until, &g_stop, m);
    if (r == RxResult::kNothing && o.poll_us > 0 && timeout_ms > 0) {
      // Nothing queued: sleep on a timer, not on the socket, so that no sender pays for waking
      // this process per datagram; then take what came meanwhile.
      lvi::clock::SleepUntilNs(std::min(until, now + int64_t{1000} * o.poll_us),
                               [] { return g_stop.load(); });
      r = bus->Receive(0, &g_stop, m);
    }
    if (r == RxResult::kError) return -1;
    if (r != RxResult::kMessage) return 0;  // kBudgetSpent: other traffic only (fragments, junk)
    channel.assign(m.channel_name);
    logger.Handle(channel, m.data, m.len, lvi::clock::WallUs());
    return 1;
  };
  // Warned only once every input is valid, so that a bad file still gives one line.
  if (!ls.auth.secure()) std::cerr << lvi::wire::InsecureWarning("lvi_logger") << std::endl;
  if (o.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    // Not fatal: the logger still records everything, its pages are just not pinned.
    std::fprintf(stderr, "lvi_logger: warning: mlockall failed (%s); running with pageable memory\n",
                 std::strerror(errno));
  }
  lvi::cli::InstallStopSignals(OnSignal);
  if (!o.quiet) {
    std::cout << "lvi_logger: listening on " << url << (ls.event_log_path.empty() ? "" : ", log " + ls.event_log_path)
              << std::endl;
  }
  const std::string end_reason = Record(o, url, pump, logger, metrics);
  // Drain whatever is already queued so nothing received is lost (the stop flag is set now).
  g_stop.store(false);
  for (int i = 0; i < 100000 && pump(0) > 0; ++i) {
  }
  logger.Finish();
  const nlohmann::json j = Summary(o, url, end_reason, logger, metrics, ls.auth.secure(), bus.get());
  if (!summary_path.empty()) lvi::tools::WriteJsonFile(summary_path, j);
  if (!o.quiet) {
    PrintSummary(j, std::cout);
    if (!summary_path.empty()) std::cout << "  summary: " << summary_path << "\n";
    std::cout.flush();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"lvi_logger: records every LCM channel to an event log (lcm-logplayer), a per-tick "
               "CSV and a summary JSON; stops on SIGINT/SIGTERM, --duration or --idle-timeout.",
               "lvi_logger"};
  app.add_option("--lcm-url", o.lcm_url,
                 "LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0; with "
                 "split=1 it reads both ports)");
  app.add_option("--transport", o.transport,
                 "auto (default): udpm:// URLs on lvictl's own udpm socket (bound to the group, "
                 "fragments refused, docs/SECURITY.md), others on the LCM library; udpm; lcm")
      ->check(CLI::IsMember({"auto", "udpm", "lcm"}))->capture_default_str();
  app.add_option("--out", o.out_dir, "output directory: events.lcmlog, ticks.csv, summary.json");
  app.add_option("--key-file", o.key_file,
                 "message-authentication key (32 bytes, mode 0600; lvi_keygen makes one); "
                 "required unless --insecure")
      ->envname("LVI_KEY_FILE");
  app.add_flag("--insecure", o.insecure, "verify nothing: count every message (a warning)");
  app.add_option("--event-log", o.event_log, "event log path (overrides --out)");
  app.add_option("--csv", o.csv, "per-tick CSV path (overrides --out)");
  app.add_option("--summary", o.summary, "summary JSON path (overrides --out)");
  app.add_option("--urdf", o.urdf, "robot URDF with the hard limits")->capture_default_str();
  app.add_option("--duration", o.duration, "stop after this many seconds of wall time (0 = no limit)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--idle-timeout", o.idle_timeout,
                 "stop when no message arrived for this many seconds after the first one (0 = never)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--task-duration", o.task_duration,
                 "task length, s: 'completed' requires the controller to reach it (0 = unknown)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--scenario", o.scenario, "scenario label for the summary");
  app.add_option("--scheme", o.scheme, "scheme label (default: from the status messages)");
  app.add_option("--mode", o.mode, "mode label: lockstep | realtime")
      ->check(CLI::IsMember({"lockstep", "realtime", "sim"}))->capture_default_str();
  app.add_option("--rate", o.rate, "nominal control rate, Hz (for period jitter)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--progress", o.progress, "progress line every this many seconds (0 = off)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--state-channel", o.channels.state_channel)->capture_default_str();
  app.add_option("--command-channel", o.channels.command_channel)->capture_default_str();
  app.add_option("--status-channel", o.channels.status_channel)->capture_default_str();
  app.add_option("--target-channel", o.channels.target_channel)->capture_default_str();
  app.add_option("--divergence-velocity-factor", o.metrics.divergence_velocity_factor,
                 "diverged when |qd| > factor * qd_max")->capture_default_str();
  app.add_option("--divergence-torque-factor", o.metrics.divergence_torque_factor,
                 "diverged when |tau_cmd| > factor * tau_max")->capture_default_str();
  app.add_option("--divergence-ee-error", o.metrics.divergence_ee_error_m,
                 "diverged when ee_error exceeds this, m")->capture_default_str();
  app.add_option("--recv-buf-size", o.recv_buf_size,
                 "udpm socket receive buffer, bytes, added to a udpm URL without one (0 = LCM's default)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--poll-us", o.poll_us,
                 "udpm transport: when the socket is empty, sleep this many us on a timer and read "
                 "what came meanwhile, instead of waiting on the socket (no sender then pays for "
                 "waking the logger per message: docs/CONTROLLER.md, \"Where the loop's time "
                 "goes\"); 0 = wait on the socket. The receive buffer holds the batch")
      ->check(CLI::Range(int64_t{0}, int64_t{100000}))->capture_default_str();
  app.add_flag("--quiet", o.quiet, "no progress or summary on stdout");
  app.add_flag("--mlockall", o.lock_memory,
               "lock all memory (mlockall MCL_CURRENT | MCL_FUTURE): no page faults, resident set fixed after start-up");
  return lvi::cli::RunMain(app, argc, argv, [&] { return Run(o); });
}
