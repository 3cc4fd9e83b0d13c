#pragma once
// Counts heap allocations made by the calling thread between start() and stop().
//
// The counting itself is the process-wide hook of app/runtime (alloc_hook.hpp), the
// same one convoyd uses on itself; this is the per-thread view tests need. Sanitizer
// builds replace malloc themselves; there available() returns false so tests can skip.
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
