// thread_sched reads a thread's scheduling back from the kernel by its name. Library
// threads (Cyclone's receive thread) name themselves only once running, so a read right
// after the library returns can miss them: the bounded wait is what finds them.
#include <pthread.h>

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "convoy/runtime/realtime.hpp"

namespace rt = convoy::runtime;

TEST(ThreadSched, AThreadThatNamesItselfLateIsFoundOnlyByTheWait) {
  std::atomic<bool> name_now{false}, done{false};
  std::thread late([&] {
    while (!name_now.load()) std::this_thread::yield();
    pthread_setname_np(pthread_self(), "convoy-late");
    while (!done.load()) std::this_thread::yield();
  });
  // The thread exists but has not named itself: what a read without waiting sees.
  EXPECT_EQ(rt::thread_sched("convoy-late"), "");
  name_now.store(true);
  const std::string found = rt::thread_sched("convoy-late", 5'000'000'000);
  done.store(true);
  late.join();
  EXPECT_EQ(found, "SCHED_OTHER");
}

TEST(ThreadSched, TheWaitEndsWithNothingWhenNoThreadHasTheName) {
  EXPECT_EQ(rt::thread_sched("no-such-thread", 20'000'000), "");
}
