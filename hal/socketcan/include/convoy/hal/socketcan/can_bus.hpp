#pragma once
// The CAN bus on the real-time path: struct can_frame in and out of one descriptor,
// one non-blocking system call per frame, no allocation, no exception, no lock.
//
// The descriptor is a raw CAN socket from open_socketcan() on the truck, or one end of
// an AF_UNIX SOCK_SEQPACKET socketpair carrying struct can_frame datagrams in tests; the
// code cannot tell them apart. Frame contents are the codec's business (VESC); this
// layer moves frames, stamps them with CLOCK_MONOTONIC, turns error frames into a
// BusState and counts what went wrong.
//
// Threads: send() on one thread and receive()/drain() on one thread (the same or
// another); counters(), state() and last_errno() on any thread.
#include <linux/can.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>

#include "convoy/hal/can_tap.hpp"
#include "convoy/hal/socketcan/bus_state.hpp"
#include "convoy/hal/socketcan/clock_mapping.hpp"
#include "convoy/hal/socketcan/open_socketcan.hpp"
#include "convoy/hal/types.hpp"

struct msghdr;  // <sys/socket.h>, needed only by the implementation

namespace convoy::hal::socketcan {

// The counters, as a snapshot (T = std::uint64_t) and as the bus keeps them
// (T = std::atomic<std::uint64_t>, relaxed: each is a statistic on its own).
template <class T>
struct CanBusCountersT {
  T frames_rx{};            // data frames handed to the caller
  T frames_tx{};            // frames the kernel accepted for sending
  T tx_queue_full{};        // sends refused for a full queue (EAGAIN: socket buffer, ENOBUFS: device queue)
  T tx_errors{};            // sends refused otherwise (ENETDOWN, EBADF, a frame longer than 8 bytes, ...)
  T rx_errors{};            // receives failing otherwise than "nothing pending"; end of stream
  T malformed{};            // datagrams dropped for not being one classic can_frame
  T error_frames{};         // error frames received (each also counted by class below)
  T bus_off{};              // ... reporting CAN_ERR_BUSOFF
  T error_passive{};        // ... reporting CRTL TX/RX passive
  T error_warning{};        // ... reporting CRTL TX/RX warning (and not passive)
  T restarted{};            // ... reporting CAN_ERR_RESTARTED
  T tx_timeout{};           // ... reporting CAN_ERR_TX_TIMEOUT
  T controller_overflow{};  // ... reporting CRTL RX/TX overflow: the controller lost frames
  T rx_untimestamped{};     // data frames without a kernel timestamp (read time used instead)
  T rx_kernel_drops{};      // frames the kernel dropped for a full receive queue (SO_RXQ_OVFL), total
};
using CanBusCounters = CanBusCountersT<std::uint64_t>;

struct ReceivedFrame {
  can_frame frame{};
  std::int64_t t_mono_ns = 0;  // arrival, CLOCK_MONOTONIC [ns]
};

// Whether the bus closes its descriptor: by default it only borrows it, so the one who
// opened it (the backend's configure) closes it, once, after the bus is gone.
enum class FdOwnership : std::uint8_t { kBorrowed, kOwned };

class CanBus {
 public:
  explicit CanBus(int fd, FdOwnership ownership = FdOwnership::kBorrowed) noexcept;
  ~CanBus();
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  // One non-blocking send. kOk: the kernel took the frame. kFault: it did not (a full
  // queue counts tx_queue_full, anything else tx_errors); never waits, never retries:
  // the next period's frame supersedes this one.
  [[nodiscard]] HalStatus send(const can_frame& frame) noexcept;

  // One non-blocking receive. kOk: a data frame in `out`, its arrival in `t_mono_ns`.
  // kNoData: no data frame this call (nothing pending, or an error frame taken into
  // state(), or a malformed datagram dropped and counted). kFault: the descriptor
  // failed (rx_errors, last_errno()). `out` and `t_mono_ns` change only on kOk.
  [[nodiscard]] HalStatus receive(can_frame& out, std::int64_t& t_mono_ns) noexcept;

  // Receives into `out` until it is full or nothing is pending; returns how many data
  // frames it holds. At most out.size() receive calls, so a burst of error frames or
  // garbage cannot hold the HAL task longer than a full array would.
  [[nodiscard]] std::size_t drain(std::span<ReceivedFrame> out) noexcept;

  [[nodiscard]] BusState state() const noexcept { return state_.load(std::memory_order_relaxed); }
  [[nodiscard]] CanBusCounters counters() const noexcept;
  // errno of the last failed send or receive (0: none yet), for the run report.
  [[nodiscard]] int last_errno() const noexcept { return last_errno_.load(std::memory_order_relaxed); }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  // Realtime-to-monotonic mapping of kernel timestamps; read on the receiving thread.
  [[nodiscard]] const RealtimeToMonotonic& clock_mapping() const noexcept { return clock_; }
  // Every frame sent and every data frame received is shown to `tap` too (the field log);
  // null: none. Set before the bus is used.
  void set_tap(CanTap* tap) noexcept { tap_ = tap; }

 private:
  enum class RxOutcome : std::uint8_t { kFrame, kEmpty, kNotData, kFailed };
  CanTap* tap_ = nullptr;
  struct Ancillary {
    std::int64_t realtime_ns = 0;  // kernel receive timestamp, 0: none
  };

  RxOutcome receive_one(can_frame& out, std::int64_t& t_mono_ns) noexcept;
  Ancillary read_ancillary(msghdr& msg) noexcept;
  std::int64_t arrival_ns(const Ancillary& ancillary, std::int64_t read_ns) noexcept;
  void take_error_frame(const can_frame& error) noexcept;
  RxOutcome fail_rx(int err) noexcept;
  static void bump(std::atomic<std::uint64_t>& counter) noexcept {
    counter.fetch_add(1, std::memory_order_relaxed);
  }

  int fd_;
  FdOwnership ownership_;
  std::atomic<BusState> state_{BusState::kActive};
  std::atomic<int> last_errno_{0};
  CanBusCountersT<std::atomic<std::uint64_t>> counters_;
  RealtimeToMonotonic clock_;
};

}  // namespace convoy::hal::socketcan
