#pragma once
// Per-task timing figures as a cyclictest-like table and as JSON. Report-time code
// (allocates); it reads the fixed histograms the tasks filled while running.
#include <cstdio>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "convoy/runtime/histogram.hpp"
#include "convoy/runtime/task_table.hpp"

namespace convoy::runtime {

struct TaskReport {
  const TaskSpec* spec = nullptr;
  std::int64_t period_ns = 0;  // in effect (the control period comes from config)
  std::int64_t budget_ns = 0;
  bool realtime = false;       // SCHED_FIFO granted
  bool pinned = false;
  const TaskStats* stats = nullptr;
};

void print_profile_table(std::FILE* out, std::span<const TaskReport> tasks, double seconds);
[[nodiscard]] nlohmann::json profile_json(std::span<const TaskReport> tasks);

}  // namespace convoy::runtime
