#pragma once
// Counts heap allocations made by the calling thread between start() and stop().
//
// The counter interposes malloc, calloc, realloc, aligned allocations and every form of
// operator new for the whole test executable (glibc: the originals are reached through
// __libc_malloc and friends). Eigen's aligned allocator calls malloc directly, so both
// families must be covered. Sanitizer builds replace malloc themselves; there the
// interposition is compiled out and available() returns false so tests can skip.
#include <cstdint>

namespace convoy::testing {

class AllocCounter {
 public:
  static bool available();
  void start();
  // Number of allocations since start() on this thread.
  std::int64_t stop();

 private:
  std::int64_t begin_ = 0;
};

}  // namespace convoy::testing
