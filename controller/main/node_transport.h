#pragma once
// The one transport a control loop uses (controller/main/control_loop.h): publish bytes, and
// wait for the next state message. Two implementations:
//
//   LcmTransport      one lcm::LCM the loop's own thread owns: publish, and wait for the LCM
//                     file descriptor with ppoll (nanosecond timeout) then handle one message.
//                     lvi_controller uses it (udpm:// or any URL of a separate process).
//   MailboxTransport  a subscription on an lcm::LCM whose handle() ANOTHER thread runs (in one
//                     process over memq://, LCM delivers on the instance that published, so the
//                     plant loop's thread runs every callback): the callback copies the state
//                     bytes into a fixed ring (no allocation) and the loop waits on it. Publish
//                     goes to the same instance (LCM's publish is thread safe). Tests use it to
//                     run the real loop against the real plant loop in one process.
//
//   UdpmTransport     common/transport/udpm_bus.h (LCM's udpm wire format on one socket that the
//                     loop's thread reads itself: no LCM receive thread, no notify pipe, no
//                     per-channel state, fragments refused, bound to the group on one interface,
//                     the deadline and the stop flag checked between any two datagrams).
//                     lvi_controller uses it for udpm:// URLs (--transport).
//
// None allocates per message (LCM's memq provider itself does; a test that proves the loop
// heap-free uses a transport of its own, tests/node/).
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "common/transport/udpm_bus.h"
#include "controller/lcm/controller_node.h"

namespace lvi::control {

using lvi::transport::RxResult;

// Receives raw state bytes (the loop's ControllerNode::OnBytes).
class StateSink {
 public:
  virtual ~StateSink() = default;
  // arrival_ns: when it was read. rx: what the transport knows of the read (udpm only; zeros
  // elsewhere): the kernel's receive stamp and whether the reader was woken by it.
  struct RxInfo {
    int64_t kernel_arrival_ns = 0;  // SO_TIMESTAMPNS on CLOCK_MONOTONIC; 0 = none
    bool woken = false;             // lvi::transport::Message::woken
  };
  virtual void OnStateBytes(const void* data, int len, int64_t arrival_ns, RxInfo rx) = 0;
  // Raw task_target_t bytes (transports given a target channel); ignored by default.
  virtual void OnTargetBytes(const void* /*data*/, int /*len*/) {}
};

class NodeTransport : public Publisher {
 public:
  // Waits until one message arrives (then hands it to sink with its arrival time, CLOCK_MONOTONIC
  // ns taken when it was read, and returns kMessage) or until the absolute CLOCK_MONOTONIC time
  // until_ns (kNothing), or a signal interrupts the wait (kNothing). kError on a transport
  // error; kBudgetSpent (udpm only) when it stopped past until_ns after a run of datagrams not
  // for it: more may be queued, so a drain calls again. Never throws.
  virtual RxResult Receive(int64_t until_ns, StateSink& sink) = 0;
  // Inside [spin_from_ns, spin_until_ns) (absolute CLOCK_MONOTONIC), Receive polls without
  // sleeping; before and after, it sleeps (UdpmTransport: UdpmBus::SpinWindow; the others ignore
  // it). An empty window: never spin.
  virtual void SpinWindow(int64_t /*spin_from_ns*/, int64_t /*spin_until_ns*/) {}
};

class LcmTransport final : public NodeTransport {
 public:
  // Subscribes to state_channel on lcm (which must outlive this), and to target_channel unless
  // it is empty (its messages go to the sink's OnTargetBytes).
  LcmTransport(lcm::LCM& lcm, const std::string& state_channel, const std::string& target_channel = "");
  ~LcmTransport() override;
  int Publish(const std::string& channel, const uint8_t* data, int len) override;
  RxResult Receive(int64_t until_ns, StateSink& sink) override;

 private:
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void OnTargetRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
  lcm::Subscription* target_sub_ = nullptr;
  StateSink* sink_ = nullptr;  // set during Receive
  int delivered_ = 0;
};

class UdpmTransport final : public NodeTransport {
 public:
  // The receive buffer: a state is ~300 bytes; any longer datagram is truncated and dropped.
  static constexpr int kMaxBytes = 4096;
  // Opens url ("" = LCM_DEFAULT_URL or LCM's default) for state_channel and, when not "",
  // target_channel (as LcmTransport's). `stop` (may be null): Receive returns 0 once it is true.
  // command_channel: the channel this loop publishes its commands on, sent to PORT+1 when the
  // URL says split=1 (UdpmBus); the bus then reads PORT only.
  // Throws std::runtime_error (one line) on a bad URL or a socket error.
  UdpmTransport(const std::string& url, const std::string& state_channel,
                const std::string& target_channel = "", const std::atomic<bool>* stop = nullptr,
                const std::string& command_channel = "");
  int Publish(const std::string& channel, const uint8_t* data, int len) override;
  RxResult Receive(int64_t until_ns, StateSink& sink) override;
  void SpinWindow(int64_t spin_from_ns, int64_t spin_until_ns) override {
    bus_.SpinWindow(spin_from_ns, spin_until_ns);
  }
  // True when url is a udpm:// URL this transport handles.
  static bool Handles(const std::string& url);
  const lvi::transport::RxCounters& counters() const { return bus_.counters(); }

 private:
  lvi::transport::UdpmBus bus_;
  const std::atomic<bool>* stop_;
};

class MailboxTransport final : public NodeTransport {
 public:
  static constexpr int kSlots = 16;
  static constexpr int kSlotBytes = 4096;  // a 6-joint state is 300 bytes; larger ones dropped
  MailboxTransport(lcm::LCM& lcm, const std::string& state_channel);
  ~MailboxTransport() override;
  int Publish(const std::string& channel, const uint8_t* data, int len) override;
  RxResult Receive(int64_t until_ns, StateSink& sink) override;
  int64_t overflowed() const;  // messages dropped: ring full or too large

 private:
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  struct Slot {
    int len = 0;
    int64_t arrival_ns = 0;
    std::array<uint8_t, kSlotBytes> data{};
  };
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::array<Slot, kSlots> ring_{};
  int head_ = 0, count_ = 0;
  int64_t overflowed_ = 0;
  Slot out_;  // the loop thread's copy of the slot it hands on
};

}  // namespace lvi::control
