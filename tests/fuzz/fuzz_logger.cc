// Fuzz target: the logger's per-channel decode and checks, exactly as lvi_logger runs them:
// bytes published on an in-process LCM (memq://) to a Logger that feeds RunMetrics. The tag
// byte picks the channel of each message (state, command, status, other). Invariants: every
// message is counted, the summary can be written, and (libFuzzer's -malloc_limit_mb) no message
// makes the logger allocate without bound. Exceptions caught in the handler are allowed (the
// logger's contract counts them as handler_errors).
#include <cstdlib>
#include <sstream>

#include <lcm/lcm-cpp.hpp>

#include "model/arm_model.h"
#include "tests/fuzz/fuzz_common.h"
#include "metrics/logger.h"
#include "metrics/model_limits.h"
#include "metrics/run_metrics.h"
#include "lvi/channels.h"

namespace {
lvi::tools::Limits PumaLimits() {
  return lvi::tools::LimitsOf(lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF));
}
lcm::LCM& Lcm() {
  static lcm::LCM* l = new lcm::LCM("memq://");
  return *l;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const lvi::tools::Limits limits = PumaLimits();
  static const char* kChannels[4] = {lvi::kStateChannel, lvi::kCommandChannel, lvi::kStatusChannel,
                                     "OTHER"};
  lvi::tools::MetricsSettings ms;
  lvi::tools::RunMetrics metrics(limits, ms);
  lvi::tools::Logger logger(Lcm(), metrics, lvi::tools::LoggerSettings{});
  const lvi::fuzz::Messages m = lvi::fuzz::Split(data, size);
  int i = 0;
  for (const auto& p : m.parts) {
    const char* ch = kChannels[(m.tag >> (2 + 2 * (i++ % 3))) & 3u];
    Lcm().publish(ch, p.data(), static_cast<unsigned>(p.size()));
    Lcm().handleTimeout(100);
  }
  logger.Finish();
  if (logger.messages_received() != static_cast<int64_t>(m.parts.size())) std::abort();
  std::ostringstream os;
  os << metrics.Summary(lvi::tools::RunInfo{}).dump();
  return 0;
}
