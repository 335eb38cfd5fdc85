#include "common/cli/signals.h"
#include "tools/fault/fault_common.h"

#include <algorithm>
#include <csignal>
#include <stdexcept>

#include "common/clock/clock.h"
#include "lvi/channels.h"
#include "lvi/wire_check.h"

namespace lvi::tools::fault {
namespace {

std::atomic<bool> g_stop{false};
wire::Authenticator g_auth;

extern "C" void OnSignal(int) { g_stop.store(true); }

}  // namespace

CommonOptions::CommonOptions()
    : state_ch(lvi::kStateChannel), cmd_ch(lvi::kCommandChannel), status_ch(lvi::kStatusChannel) {}

void AddCommonOptions(CLI::App* s, CommonOptions& c, bool lcm_flags) {
  if (lcm_flags) s->add_option("--lcm-url", c.url, "LCM URL (default: LCM_DEFAULT_URL)");
  s->add_option("--key-file", c.key_file,
                "sign what is published and verify what is read with this key (default: no "
                "key: nothing signed, nothing verified)");
  s->add_option("--state-channel", c.state_ch)->capture_default_str();
  s->add_option("--command-channel", c.cmd_ch)->capture_default_str();
  s->add_option("--status-channel", c.status_ch)->capture_default_str();
}

const wire::Authenticator& Auth() { return g_auth; }

void SetKeyFile(const std::string& key_file) {
  if (!key_file.empty()) g_auth = wire::Authenticator(wire::LoadKeyFile(key_file));
}

void InstallSignals() { cli::InstallStopSignals(OnSignal); }

bool Stopped() { return g_stop.load(); }

double NowS() { return clock::MonotonicS(); }
int64_t WallUs() { return clock::WallUs(); }

lcm::LCM& OpenLcm(std::optional<lcm::LCM>& slot, const std::string& url) {
  slot.emplace(url);
  if (!slot->good()) throw std::runtime_error("cannot open LCM with URL \"" + url + "\"");
  return *slot;
}

void HandleFor(lcm::LCM& lcm, double seconds) {
  const double end = NowS() + seconds;
  while (!Stopped()) {
    const double left = end - NowS();
    if (left <= 0) break;
    lcm.handleTimeout(static_cast<int>(std::max(1.0, std::min(left * 1000.0, 50.0))));
  }
}

int PublishBytes(lcm::LCM& lcm, const std::string& channel, std::vector<uint8_t> bytes) {
  g_auth.Sign(channel, bytes.data(), static_cast<int>(bytes.size()));
  return lcm.publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
}

void PutNumJoints(std::vector<uint8_t>& bytes, int offset, int32_t n) {
  const auto u = static_cast<uint32_t>(n);
  const auto off = static_cast<std::size_t>(offset);
  if (bytes.size() < off + 4) return;
  for (int b = 0; b < 4; ++b) bytes[off + static_cast<std::size_t>(b)] = static_cast<uint8_t>(u >> (24 - 8 * b));
}

StateListener::StateListener(lcm::LCM& lcm, const std::string& channel) : lcm_(lcm) {
  sub_ = lcm_.subscribe(channel, &StateListener::On, this);
}

StateListener::~StateListener() {
  if (sub_ != nullptr) lcm_.unsubscribe(sub_);
}

void StateListener::WaitFirst(double timeout, const std::string& what) {
  const double t0 = NowS();
  while (count_ == 0 && !Stopped()) {
    if (NowS() - t0 > timeout) throw std::runtime_error(what);
    lcm_.handleTimeout(50);
  }
}

void StateListener::On(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  const int len = static_cast<int>(rbuf->data_size);
  if (!reader_) {
    // The first authentic, well-formed state fixes the joint count.
    if (g_auth.Verify(channel, rbuf->data, len) != wire::AuthCheck::kOk) return;
    if (!lvi::JointStateLayoutOk(rbuf->data, len)) return;
    const int32_t n = lvi::ReadInt32BigEndian(static_cast<const uint8_t*>(rbuf->data) +
                                              lvi::kJointStateNumJointsOffset);
    if (n < 1) return;
    reader_.emplace(n);
  }
  if (reader_->Read(g_auth, channel, rbuf->data, len) != wire::ViewCheck::kOk) return;
  const lvi::joint_state_t& s = reader_->message();
  if (s.seq < 0 || (count_ > 0 && s.seq < last_.seq)) return;
  last_ = s;
  ++count_;
}

}  // namespace lvi::tools::fault
