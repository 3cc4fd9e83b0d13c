#pragma once
// SPSC ring for streams between two threads (log records, events): one producer, one
// consumer, fixed capacity, no allocation after construction, wait-free on both sides.
//
// Boost.Lockfree's spsc_queue fits this exactly: compile-time capacity (storage inside
// the object, no heap), wait-free push/pop, correct acquire/release ordering. We wrap it
// only to give the one interface our code uses ([[nodiscard]] try_push / try_pop) and a
// drop counter, so a full ring is visible instead of silent.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include <boost/lockfree/spsc_queue.hpp>

namespace convoy::runtime {

template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "records cross threads by copy");
  static_assert(Capacity >= 2);

 public:
  // Producer side. false when the ring is full: the item is not stored and counted.
  [[nodiscard]] bool try_push(const T& item) noexcept {
    if (q_.push(item)) return true;
    dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return false;
  }
  // Consumer side. false when empty.
  [[nodiscard]] bool try_pop(T& out) noexcept { return q_.pop(out); }

  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  boost::lockfree::spsc_queue<T, boost::lockfree::capacity<Capacity>> q_;
  std::atomic<std::uint64_t> dropped_{0};  // written by the producer only
};

}  // namespace convoy::runtime
