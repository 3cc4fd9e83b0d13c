#include "alloc_counter.hpp"

#include "convoy/runtime/alloc_hook.hpp"

namespace convoy::testing {

bool AllocCounter::available() { return runtime::alloc::available(); }
void AllocCounter::start() { begin_ = runtime::alloc::thread_count(); }
std::int64_t AllocCounter::stop() { return runtime::alloc::thread_count() - begin_; }

}  // namespace convoy::testing
