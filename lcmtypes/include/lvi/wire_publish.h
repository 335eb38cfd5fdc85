#pragma once
// Publishing a signed lvi message (lvi/wire_auth.h) on an lcm::LCM: the one way the plant, the
// controller and the tools put a message on the bus.
#include <cstdint>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lvi/wire_auth.h"

namespace lvi::wire {

// Encodes msg into buf (grown only when too small), signs it for `channel` (a zero MAC without a
// key) and publishes the bytes. Returns LCM's status (0 = ok), or -1 when msg could not be
// encoded. Heap-free once buf has the message's size.
template <class Msg>
int PublishSigned(lcm::LCM& lcm, const Authenticator& auth, const std::string& channel,
                  const Msg& msg, std::vector<uint8_t>& buf) {
  const int len = auth.EncodeSigned(channel, msg, buf);
  return len < 0 ? -1 : lcm.publish(channel, buf.data(), static_cast<unsigned int>(len));
}

}  // namespace lvi::wire
