#include "controller/main/tick_warmer.h"

#include <cstring>
#include <stdexcept>
#include <utility>

#include "lvi/wire_check.h"

namespace lvi::control {

namespace {

int StateBytes(int num_joints) {
  if (num_joints < 1 || num_joints > lvi::kMaxWireJoints) {
    throw std::invalid_argument("TickWarmer: num_joints must be in [1, " + std::to_string(lvi::kMaxWireJoints) + "]");
  }
  return lvi::kJointStateFixedBytes + num_joints * lvi::kJointStateBytesPerJoint;
}

}  // namespace

TickWarmer::TickWarmer(int num_joints, const wire::Authenticator& auth, std::string state_channel,
                       std::string command_channel)
    : auth_(auth), state_channel_(std::move(state_channel)), command_channel_(std::move(command_channel)),
      reader_(num_joints), state_bytes_(static_cast<size_t>(StateBytes(num_joints))) {
  lvi::joint_command_t sizing{};
  sizing.num_joints = num_joints;
  sizing.tau.resize(static_cast<size_t>(num_joints));
  command_bytes_.resize(static_cast<size_t>(sizing.getEncodedSize()));  // every command's size
}

void TickWarmer::Remember(const void* data, int len) noexcept {
  if (len != static_cast<int>(state_bytes_.size())) {
    state_len_ = 0;
    return;
  }
  std::memcpy(state_bytes_.data(), data, static_cast<size_t>(len));
  state_len_ = len;
}

bool TickWarmer::Warm(const lvi::joint_command_t& last_command) noexcept {
  bool ok = state_len_ > 0 &&
            reader_.Read(auth_, state_channel_, state_bytes_.data(), state_len_) == wire::ViewCheck::kOk;
  // EncodeSigned resizes only a buffer too small: sized above for this controller's commands.
  ok = auth_.EncodeSigned(command_channel_, last_command, command_bytes_) > 0 && ok;
  if (ok) ++warmed_;
  return ok;
}

}  // namespace lvi::control
