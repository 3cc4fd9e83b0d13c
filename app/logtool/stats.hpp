#pragma once
// Small helpers convoy-log's subcommands share.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace convoy::logtool {

// The nearest-rank percentile, as convoy-sim reports its solve times (q in [0, 1]); 0 for none.
[[nodiscard]] inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

// A whole number written as text (run metadata), or nothing.
[[nodiscard]] inline std::optional<long long> parse_int(const std::string& s) {
  try {
    std::size_t used = 0;
    const long long v = std::stoll(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// ...as JSON: the number, or null.
[[nodiscard]] inline nlohmann::ordered_json int_or_null(const std::string& s) {
  const auto v = parse_int(s);
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

// printf onto a string.
__attribute__((format(printf, 2, 3))) inline void appendf(std::string& s, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if (static_cast<std::size_t>(n) < sizeof buf) {
    s.append(buf, static_cast<std::size_t>(n));
    return;
  }
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  va_start(ap, fmt);
  std::vsnprintf(big.data(), big.size(), fmt, ap);
  va_end(ap);
  big.resize(static_cast<std::size_t>(n));
  s += big;
}

}  // namespace convoy::logtool
