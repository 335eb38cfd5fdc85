#pragma once
// The wire half of lvi_controller --warm (LoopOptions::warm, control_loop.h): at a release that
// no state beat, the loop runs the tick's wire code once on copies, so that the tick that follows
// finds its code and the key's, the hash's and the codec's memory in the caches after the sleep:
//   the read    the MAC check, the layout check and the decode of the last accepted state's
//               datagram (its bytes as they came, kept by Remember) into a scratch
//               wire::StateReader: what ControllerNode::OnBytes runs first on the next state;
//   the encode  the encode and the signature of the last command into a scratch buffer: what
//               ControllerNode::Tick runs on its command before the send.
// Nothing of the node is read but the last command, nothing of it is written: its receiver, its
// counters, its command and its send buffer stay as they were, nothing is published, so no
// command changes. Allocation-free after construction (the buffers are sized here for
// num_joints). Not thread safe: the loop's thread calls everything.
#include <cstdint>
#include <string>
#include <vector>

#include "lvi/joint_command_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_view.h"

namespace lvi::control {

class TickWarmer {
 public:
  // num_joints >= 1 (throws std::invalid_argument otherwise); the channels are the ones the MACs
  // are bound to (LoopOptions::state_channel, command_channel).
  TickWarmer(int num_joints, const wire::Authenticator& auth, std::string state_channel,
             std::string command_channel);

  // Keeps a copy of an accepted state's bytes (the loop calls it for each new state). A length
  // other than a num_joints state's is not kept (the read is then skipped). Never throws.
  void Remember(const void* data, int len) noexcept;
  // The read (when a state was kept) and the encode of `last_command`; returns true when both
  // ran and passed (the read verified and decoded, the encode signed). Never throws.
  bool Warm(const lvi::joint_command_t& last_command) noexcept;

  int64_t warmed() const { return warmed_; }  // Warm calls that returned true
  // The scratch results of the last Warm (tests): the decoded state, the signed command.
  const wire::StateReader& reader() const { return reader_; }
  const std::vector<uint8_t>& command_bytes() const { return command_bytes_; }

 private:
  wire::Authenticator auth_;
  std::string state_channel_, command_channel_;
  wire::StateReader reader_;
  std::vector<uint8_t> state_bytes_, command_bytes_;
  int state_len_ = 0;  // 0: nothing kept
  int64_t warmed_ = 0;
};

}  // namespace lvi::control
