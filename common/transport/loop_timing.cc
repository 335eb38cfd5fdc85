#include "common/transport/loop_timing.h"

namespace lvi::transport {
namespace {

HopPercentiles Percentiles(const stats::Histogram& h) {
  HopPercentiles p;
  if (h.empty()) return p;
  const stats::HistogramSummary s = h.Summarize();
  p.count = s.count;
  p.p50 = s.p50;
  p.p99 = s.p99;
  p.max = s.max;
  p.mean = s.mean;
  return p;
}

double Us(int64_t from, int64_t to) { return 1e-3 * static_cast<double>(to - from); }

}  // namespace

const char* ToString(Hop h) {
  switch (h) {
    case Hop::kStateFill: return "state_fill";
    case Hop::kStateTransit: return "state_transit";
    case Hop::kVerifyDecode: return "verify_decode";
    case Hop::kReleaseWait: return "release_wait";
    case Hop::kStep: return "step";
    case Hop::kSign: return "sign";
    case Hop::kCommandTransit: return "command_transit";
    case Hop::kPlantHold: return "plant_hold";
    case Hop::kCount: break;
  }
  return "unknown";
}

ChainCheck HopsOf(const ChainStamps& s, std::array<double, kHopCount>& us) noexcept {
  const std::array<int64_t, kHopCount + 1> t = {s.state_step_done, s.state_publish,   s.arrival,
                                                s.decoded,         s.tick_start,      s.step_done,
                                                s.command_signed,  s.command_receive, s.command_apply};
  if (s.command_sent == 0) return ChainCheck::kIncomplete;
  for (const int64_t v : t) {
    if (v == 0) return ChainCheck::kIncomplete;
  }
  for (size_t i = 1; i < t.size(); ++i) {
    if (t[i] < t[i - 1]) return ChainCheck::kOutOfOrder;
  }
  if (s.command_sent < s.command_signed) return ChainCheck::kOutOfOrder;
  for (size_t i = 0; i < us.size(); ++i) us[i] = Us(t[i], t[i + 1]);
  return ChainCheck::kOk;
}

LoopTimer::LoopTimer() : ring_(kRing), hops_(kHopCount) {}

void LoopTimer::OnTick(int64_t seq, const ChainStamps& s) noexcept {
  if (seq < 0) return;
  Slot& slot = ring_[static_cast<size_t>(seq % kRing)];
  if (slot.seq == seq && slot.has_echo && !slot.has_tick && !slot.done) {
    const int64_t receive = slot.s.command_receive, apply = slot.s.command_apply;
    slot.s = s;  // the echo came first (the plant applied it before this side saw the tick)
    slot.s.command_receive = receive;
    slot.s.command_apply = apply;
    slot.has_tick = true;
    Record(slot);
    return;
  }
  if (slot.seq >= 0 && slot.has_tick && !slot.done) ++incomplete_;  // never applied, or echo lost
  slot = Slot{};
  slot.seq = seq;
  slot.has_tick = true;
  slot.s = s;
  slot.s.command_receive = slot.s.command_apply = 0;
}

void LoopTimer::OnPlantEcho(int64_t state_seq, int64_t publish, int64_t prev_sent, int64_t timed_seq,
                            int64_t receive, int64_t apply) noexcept {
  if (state_seq == last_state_seq_ + 1 && last_publish_ != 0 && prev_sent >= last_publish_) {
    state_send_.Add(Us(last_publish_, prev_sent));
  }
  if (state_seq > last_state_seq_) {
    last_state_seq_ = state_seq;
    last_publish_ = publish;
  }
  if (timed_seq < 0 || apply == 0) return;
  Slot& slot = ring_[static_cast<size_t>(timed_seq % kRing)];
  if (slot.seq == timed_seq) {
    if (slot.done || slot.has_echo) return;  // recorded, or a repeat of an echo kept
    slot.s.command_receive = receive;
    slot.s.command_apply = apply;
    slot.has_echo = true;
    Record(slot);
    return;
  }
  if (timed_seq < slot.seq) return;  // older than the slot's command: too late to pair
  if (slot.seq >= 0 && slot.has_tick && !slot.done) ++incomplete_;
  slot = Slot{};  // the echo before its tick: kept until OnTick(timed_seq)
  slot.seq = timed_seq;
  slot.has_echo = true;
  slot.s.command_receive = receive;
  slot.s.command_apply = apply;
}

void LoopTimer::OnStateRead(int64_t publish, int64_t kernel, int64_t read, bool woken) noexcept {
  if (!(publish > 0 && kernel >= publish && read >= kernel)) {
    ++reads_unsplit_;
    return;
  }
  state_queue_.Add(Us(publish, kernel));
  state_pickup_.Add(Us(kernel, read));
  if (woken) state_pickup_woken_.Add(Us(kernel, read));
}

void LoopTimer::Record(Slot& slot) noexcept {
  slot.done = true;
  const ChainStamps& s = slot.s;
  std::array<double, kHopCount> us{};
  const ChainCheck c = HopsOf(s, us);
  if (c == ChainCheck::kIncomplete) {
    ++incomplete_;
    return;
  }
  // Each side's difference on its own clock: meaningful across two hosts too.
  if (s.command_receive >= s.state_publish && s.command_signed >= s.arrival) {
    both_ways_.Add(Us(s.state_publish, s.command_receive) - Us(s.arrival, s.command_signed));
  }
  if (c == ChainCheck::kOutOfOrder) {
    ++out_of_order_;
    return;
  }
  ++chains_;
  for (size_t i = 0; i < us.size(); ++i) hops_[i].Add(us[i]);
  command_send_.Add(Us(s.command_signed, s.command_sent));
  tick_work_.Add(Us(s.arrival, s.command_signed));
  latency_.Add(Us(s.state_publish, s.command_sent));
  round_.Add(Us(s.state_step_done, s.command_apply));
}

LoopTimingSummary LoopTimer::Summarize() const {
  LoopTimingSummary out;
  for (size_t i = 0; i < hops_.size(); ++i) out.hops[i] = Percentiles(hops_[i]);
  out.command_send = Percentiles(command_send_);
  out.tick_work = Percentiles(tick_work_);
  out.latency = Percentiles(latency_);
  out.round = Percentiles(round_);
  out.state_send = Percentiles(state_send_);
  out.transit_both_ways = Percentiles(both_ways_);
  out.state_queue = Percentiles(state_queue_);
  out.state_pickup = Percentiles(state_pickup_);
  out.state_pickup_woken = Percentiles(state_pickup_woken_);
  out.state_reads_unsplit = reads_unsplit_;
  out.chains = chains_;
  out.incomplete = incomplete_;
  out.out_of_order = out_of_order_;
  return out;
}

}  // namespace lvi::transport
