#include "convoy/hal/socketcan/can_bus.hpp"

#include <linux/can/error.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include "convoy/hal/clock.hpp"

namespace convoy::hal::socketcan {

namespace {

// Room for the two control messages the socket is asked for (open_socketcan):
// SCM_TIMESTAMPNS and SO_RXQ_OVFL.
constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t));

}  // namespace

CanBus::CanBus(int fd, FdOwnership ownership) noexcept : fd_(fd), ownership_(ownership) {}

CanBus::~CanBus() {
  if (ownership_ == FdOwnership::kOwned && fd_ >= 0) ::close(fd_);
}

HalStatus CanBus::send(const can_frame& frame) noexcept {
  // A raw CAN socket refuses longer frames itself; a socketpair would carry them.
  if (frame.len > CAN_MAX_DLEN) {
    last_errno_.store(EINVAL, std::memory_order_relaxed);  // what CAN_RAW answers
    bump(counters_.tx_errors);
    return HalStatus::kFault;
  }
  // MSG_DONTWAIT whatever the descriptor's flags: whoever opened it may have left it
  // blocking, and the real-time path must not sleep in the kernel for queue space.
  // MSG_NOSIGNAL: a closed peer is an EPIPE counted here, not a SIGPIPE ending convoyd.
  const ssize_t n = ::send(fd_, &frame, sizeof frame, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof frame)) {
    bump(counters_.frames_tx);
    if (tap_) tap_->on_frame(frame.can_id, frame.len, frame.data, monotonic_ns(), false);
    return HalStatus::kOk;
  }
  const int err = n < 0 ? errno : EMSGSIZE;  // a short datagram send: not a frame
  last_errno_.store(err, std::memory_order_relaxed);
  // EAGAIN: our socket buffer is full (kSendBufferBytes). ENOBUFS: the interface's
  // queue is (txqueuelen; CAN drivers report a busy controller this way). Either is
  // back-pressure, not breakage; the caller drops this frame, no retry loop here.
  if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) {
    bump(counters_.tx_queue_full);
  } else {
    bump(counters_.tx_errors);
  }
  return HalStatus::kFault;
}

HalStatus CanBus::receive(can_frame& out, std::int64_t& t_mono_ns) noexcept {
  switch (receive_one(out, t_mono_ns)) {
    case RxOutcome::kFrame: return HalStatus::kOk;
    case RxOutcome::kEmpty:
    case RxOutcome::kNotData: return HalStatus::kNoData;
    case RxOutcome::kFailed: return HalStatus::kFault;
  }
  return HalStatus::kFault;
}

std::size_t CanBus::drain(std::span<ReceivedFrame> out) noexcept {
  std::size_t count = 0;
  for (std::size_t calls = 0; calls < out.size(); ++calls) {
    const RxOutcome outcome = receive_one(out[count].frame, out[count].t_mono_ns);
    if (outcome == RxOutcome::kFrame) {
      ++count;
    } else if (outcome != RxOutcome::kNotData) {
      break;  // nothing pending, or the descriptor failed: more calls would say the same
    }
  }
  return count;
}

CanBus::RxOutcome CanBus::receive_one(can_frame& out, std::int64_t& t_mono_ns) noexcept {
  clock_.count_call();
  // A CAN FD frame's room: one arriving is seen at its full size and refused, and
  // anything longer is flagged MSG_TRUNC, so only exactly sizeof(can_frame) passes.
  canfd_frame buffer{};
  alignas(cmsghdr) unsigned char control[kControlBytes];
  iovec iov{&buffer, sizeof buffer};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  // MSG_DONTWAIT for the reason send() gives.
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    const int err = errno;
    return err == EAGAIN || err == EWOULDBLOCK || err == EINTR ? RxOutcome::kEmpty : fail_rx(err);
  }
  // A CAN socket never delivers an empty datagram; on a socketpair 0 is the peer gone.
  if (n == 0) return fail_rx(EPIPE);
  const std::int64_t read_ns = monotonic_ns();
  if (n != static_cast<ssize_t>(sizeof(can_frame)) || (msg.msg_flags & MSG_TRUNC) != 0) {
    bump(counters_.malformed);
    return RxOutcome::kNotData;
  }
  can_frame frame;
  std::memcpy(&frame, &buffer, sizeof frame);
  const Ancillary ancillary = read_ancillary(msg);
  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    take_error_frame(frame);
    return RxOutcome::kNotData;
  }
  if (frame.len > CAN_MAX_DLEN) {  // the codec would read past data[7]
    bump(counters_.malformed);
    return RxOutcome::kNotData;
  }
  out = frame;
  t_mono_ns = arrival_ns(ancillary, read_ns);
  bump(counters_.frames_rx);
  if (tap_) tap_->on_frame(frame.can_id, frame.len, frame.data, t_mono_ns, true);
  return RxOutcome::kFrame;
}

CanBus::Ancillary CanBus::read_ancillary(msghdr& msg) noexcept {
  Ancillary a;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);  // CMSG_DATA need not be aligned for timespec
      a.realtime_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::uint32_t dropped = 0;
      std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
      counters_.rx_kernel_drops.store(dropped, std::memory_order_relaxed);  // the kernel's running total
    }
  }
  return a;
}

// Why map and not just read the clock: a frame may wait in the socket queue for up to a
// HAL period (or longer when the task overran) before we read it; the kernel's stamp is
// when it came off the wire, which is what control needs to age a motor reply.
std::int64_t CanBus::arrival_ns(const Ancillary& ancillary, std::int64_t read_ns) noexcept {
  if (ancillary.realtime_ns == 0) {
    bump(counters_.rx_untimestamped);  // no SO_TIMESTAMPNS on this descriptor
    return read_ns;
  }
  const std::int64_t t = clock_.to_monotonic(ancillary.realtime_ns);
  // Later than our own read can only be a realtime step since the last estimate.
  return t < read_ns ? t : read_ns;
}

void CanBus::take_error_frame(const can_frame& error) noexcept {
  bump(counters_.error_frames);
  const canid_t classes = error.can_id & CAN_ERR_MASK;
  if ((classes & CAN_ERR_TX_TIMEOUT) != 0) bump(counters_.tx_timeout);
  if ((classes & CAN_ERR_BUSOFF) != 0) bump(counters_.bus_off);
  if ((classes & CAN_ERR_RESTARTED) != 0) bump(counters_.restarted);
  if ((classes & CAN_ERR_CRTL) != 0) {
    const std::uint8_t level = error.data[1];
    if ((level & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      bump(counters_.error_passive);
    } else if ((level & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      bump(counters_.error_warning);
    }
    if ((level & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) bump(counters_.controller_overflow);
  }
  // One writer (the receiving thread): load and store need no read-modify-write.
  state_.store(next_bus_state(state_.load(std::memory_order_relaxed), error), std::memory_order_relaxed);
}

CanBus::RxOutcome CanBus::fail_rx(int err) noexcept {
  last_errno_.store(err, std::memory_order_relaxed);
  bump(counters_.rx_errors);
  return RxOutcome::kFailed;
}

CanBusCounters CanBus::counters() const noexcept {
  const auto& c = counters_;
  const auto get = [](const std::atomic<std::uint64_t>& v) { return v.load(std::memory_order_relaxed); };
  return CanBusCounters{.frames_rx = get(c.frames_rx),
                        .frames_tx = get(c.frames_tx),
                        .tx_queue_full = get(c.tx_queue_full),
                        .tx_errors = get(c.tx_errors),
                        .rx_errors = get(c.rx_errors),
                        .malformed = get(c.malformed),
                        .error_frames = get(c.error_frames),
                        .bus_off = get(c.bus_off),
                        .error_passive = get(c.error_passive),
                        .error_warning = get(c.error_warning),
                        .restarted = get(c.restarted),
                        .tx_timeout = get(c.tx_timeout),
                        .controller_overflow = get(c.controller_overflow),
                        .rx_untimestamped = get(c.rx_untimestamped),
                        .rx_kernel_drops = get(c.rx_kernel_drops)};
}

}  // namespace convoy::hal::socketcan
