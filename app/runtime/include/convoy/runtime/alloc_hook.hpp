#pragma once
// Heap allocation counting for the whole process. Linking this object into an
// executable interposes malloc, calloc, realloc, the aligned allocations and every form
// of operator new (glibc: the originals are reached through __libc_malloc and friends),
// so allocations made anywhere, Eigen's aligned ones included, are counted. Sanitizer
// builds replace malloc themselves; there the hook is compiled out and available()
// returns false.
#include <cstdint>

namespace convoy::runtime::alloc {

[[nodiscard]] bool available();
// Allocations by the calling thread since it started.
[[nodiscard]] std::int64_t thread_count();
// Allocations by all threads since the process started.
[[nodiscard]] std::int64_t process_count();

// Proves the counter works: makes one deliberate allocation the compiler cannot elide
// and checks that both counts saw it. false means the numbers cannot be trusted.
[[nodiscard]] bool self_test();

}  // namespace convoy::runtime::alloc
