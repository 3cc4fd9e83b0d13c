#include "clock_exchange.hpp"

#include <cmath>

#include "dds_util.hpp"

namespace convoy::comms {

using dds::mono_ns;
using dds::real_ns;

ClockExchange::ClockExchange(const LinkConfig& cfg, LinkEvents& events, std::atomic<std::uint64_t>& write_errors)
    : self_(cfg.self), convoy_size_(cfg.convoy_size), convoy_id_(cfg.convoy_id), events_(events),
      write_errors_(write_errors) {
  wire_offset_ns_.store(real_ns() - mono_ns());  // until set_wire_offset(): the same, to a few microseconds
  for (auto& e : clocks_) e.set_limits(cfg.clock_limits);
}

std::int64_t ClockExchange::wire_now() const { return mono_ns() + wire_offset_ns_.load(std::memory_order_relaxed); }

void ClockExchange::request() {
  if (!writer_) return;
  for (const int to : {self_ - 1, self_ + 1}) {
    if (to < 1 || (convoy_size_ > 0 && to > convoy_size_) || to > kMaxTrucks) continue;
    convoy_msg_ClockExchange r{};
    r.from = static_cast<std::uint8_t>(self_);
    r.to = static_cast<std::uint8_t>(to);
    r.convoy_id = convoy_id_;
    r.seq = seq_.fetch_add(1, std::memory_order_relaxed) + 1;
    r.reply = false;
    const std::size_t slot = r.seq % kPending;
    r.t1_ns = mono_ns();
    pending_t1_[slot].store(r.t1_ns, std::memory_order_relaxed);
    pending_[slot].store((static_cast<std::uint64_t>(r.seq) << 8) | r.to, std::memory_order_release);
    if (dds_write(writer_, &r) != DDS_RETCODE_OK) write_errors_.fetch_add(1, std::memory_order_relaxed);
  }
}

void ClockExchange::take(dds_entity_t reader, std::uint8_t heard_in) {
  constexpr int kBatch = 8;
  convoy_msg_ClockExchange buf[kBatch];
  void* samples[kBatch];
  dds_sample_info_t infos[kBatch];
  for (int i = 0; i < kBatch; ++i) samples[i] = &buf[i];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
    if (n <= 0) return;
    const std::int64_t t_mono = mono_ns();
    const std::int64_t t_wire = t_mono + wire_offset_ns_.load(std::memory_order_relaxed);
    const std::int64_t t_real = real_ns();
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) handle(buf[i], heard_in, t_mono, t_wire, t_real);
    }
  }
}

void ClockExchange::handle(const convoy_msg_ClockExchange& m, std::uint8_t heard_in, std::int64_t t_mono,
                           std::int64_t t_wire, std::int64_t t_real) {
  if (m.to != static_cast<std::uint8_t>(self_)) {
    // Between two other trucks (k-1 asking k-2): not ours, not an attack.
    events_.clock_ignored.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (m.convoy_id != convoy_id_ || m.from != heard_in || m.from == 0 || m.from > kMaxTrucks) {
    events_.clock_rejected.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (!m.reply) {
    convoy_msg_ClockExchange r{};
    r.from = static_cast<std::uint8_t>(self_);
    r.to = m.from;
    r.convoy_id = convoy_id_;
    r.seq = m.seq;
    r.reply = true;
    r.t1_ns = m.t1_ns;
    r.t2_ns = t_wire;
    r.t3_real_ns = real_ns();
    r.t3_ns = wire_now();
    if (dds_write(writer_, &r) == DDS_RETCODE_OK) {
      events_.clock_replies_sent.fetch_add(1, std::memory_order_relaxed);
    } else {
      write_errors_.fetch_add(1, std::memory_order_relaxed);
    }
    return;
  }
  // A reply counts once, and only to a request of ours still waiting for it.
  const std::size_t slot = m.seq % kPending;
  std::uint64_t want = (static_cast<std::uint64_t>(m.seq) << 8) | m.from;
  if (pending_t1_[slot].load(std::memory_order_acquire) != m.t1_ns ||
      !pending_[slot].compare_exchange_strong(want, 0, std::memory_order_acq_rel)) {
    events_.clock_rejected.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const ClockTook took = clocks_[m.from].add(m.t1_ns, m.t2_ns, m.t3_ns, t_mono);
  if (took != ClockTook::kSlow) {
    // add() has shown 0 <= t3 - t2 <= t4 - t1; t3_real is the sender's word alone.
    const std::int64_t rtt = (t_mono - m.t1_ns) - (m.t3_ns - m.t2_ns);
    const double wall = static_cast<double>(m.t3_real_ns) - static_cast<double>(t_real) + static_cast<double>(rtt / 2);
    wall_offset_ns_[m.from].store(std::abs(wall) < 9e18 ? static_cast<std::int64_t>(wall) : 0, std::memory_order_relaxed);
    wall_offset_known_[m.from].store(true, std::memory_order_release);
  }
}

ClockView ClockExchange::view(int truck, std::int64_t now_mono_ns) const {
  if (truck < 1 || truck > kMaxTrucks) return {};
  return clocks_[static_cast<std::size_t>(truck)].view(now_mono_ns);
}

ClockReport ClockExchange::report(int truck, std::int64_t now_mono_ns) const {
  ClockReport r;
  if (truck < 1 || truck > kMaxTrucks) return r;
  const auto t = static_cast<std::size_t>(truck);
  const ClockEstimate& e = clocks_[t];
  r.view = e.view(now_mono_ns);
  r.exchanges = e.exchanges();
  r.slow = e.slow();
  r.outliers = e.outliers();
  r.resets = e.resets();
  r.wall_offset_known = wall_offset_known_[t].load(std::memory_order_acquire);
  r.wall_offset_ns = wall_offset_ns_[t].load(std::memory_order_relaxed);
  return r;
}

}  // namespace convoy::comms
