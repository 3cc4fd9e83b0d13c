// Numbers and text: 1-2-5 tick steps, tick labels without float noise, titles, XML
// escaping, the truck palette.
#include "detail.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace convoy::plot {

namespace detail {

double pow10i(int e) {
  // Exact for |e| <= 22 (10^22 is the largest power of ten a double holds exactly).
  if (e < 0 || e > 22) return std::pow(10.0, e);
  double p = 1.0;
  for (int i = 0; i < e; ++i) p *= 10.0;
  return p;
}


Step find_step(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo || !std::isfinite(hi - lo)) return {};
  const int n = std::max(2, max_ticks);
  const double span = hi - lo;
  // One value, or a span below the doubles' resolution there: a step of its own magnitude.
  if (span <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {
    const int e = lo == 0.0 ? 0 : static_cast<int>(std::floor(std::log10(std::abs(lo))));
    return {1, std::clamp(e, -300, 300)};
  }
  // The step is at least span / n; start one decade below that and take the first that fits.
  const int e0 = std::clamp(static_cast<int>(std::floor(std::log10(span / n))) - 1, -320, 300);
  for (int e = e0; e <= e0 + 3; ++e) {
    for (const int m : {1, 2, 5}) {
      const Step s{m, e};
      if (s.value() > 0.0 && std::isfinite(s.value()) && s.count(lo, hi) <= n) return s;
    }
  }
  return {};
}

std::vector<double> ticks_of(const Step& s, double lo, double hi) {
  std::vector<double> out;
  if (s.mantissa == 0) return out;
  const double k0 = s.first(lo), k1 = s.last(hi);
  // Bounded: find_step allows at most a handful; a step passed in for a map axis (the
  // other axis' step) at most a few dozen.
  for (double k = k0; k <= k1 && out.size() < 200 && k + 1.0 != k; k += 1.0) out.push_back(s.tick(k));
  return out;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 20), v);
  std::string s = buf;
  // "-0", "-0.00": a negative value that rounds to zero prints as zero.
  if (s.size() > 1 && s[0] == '-' && s.find_first_not_of("0.", 1) == std::string::npos) s.erase(0, 1);
  return s;
}

std::string general(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", std::clamp(digits, 1, 17), v);
  return buf;
}

}  // namespace detail

using namespace detail;

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  return ticks_of(find_step(lo, hi, max_ticks), lo, hi);
}

double nice_step(double lo, double hi, int max_ticks) {
  const Step s = find_step(lo, hi, max_ticks);
  return s.mantissa == 0 ? 0.0 : s.value();
}

std::string tick_label(double value, double step) {
  if (!std::isfinite(value)) return "n/a";
  if (std::abs(value) >= 1e15) return general(value, 6);
  // As many decimals as the step has: 0.25 needs 2, 0.2 one, 5 none.
  int decimals = 0;
  if (std::isfinite(step) && step > 0.0) {
    while (decimals < 15) {
      const double scaled = step * pow10i(decimals);
      if (std::abs(scaled - std::round(scaled)) <= 1e-9 * scaled) break;
      ++decimals;
    }
  }
  return fixed(value, decimals);
}

std::string round_for_title(double value, int significant) {
  if (!std::isfinite(value)) return "n/a";
  if (value == 0.0) return "0";
  const int sig = std::clamp(significant, 1, 15);
  const double a = std::abs(value);
  if (a >= 1e15 || a < 1e-6) return general(value, sig);
  const int magnitude = static_cast<int>(std::floor(std::log10(a)));
  const int decimals = sig - 1 - magnitude;
  if (decimals < 0) {  // 1234.5 to 3 digits: 1230
    const double unit = pow10i(-decimals);
    return fixed(std::round(value / unit) * unit, 0);
  }
  std::string s = fixed(value, decimals);
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

std::string axis_title(const Axis& a) {
  if (a.unit.empty()) return a.label;
  if (a.label.empty()) return "[" + a.unit + "]";
  return a.label + " [" + a.unit + "]";
}

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '\'': out += "&apos;"; break;
      case '"': out += "&quot;"; break;
      default:
        // Control characters other than tab, newline and return are not allowed in XML 1.0,
        // not even as character references.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n' || c == '\r') out += c;
    }
  }
  return out;
}


const char* truck_colour(std::size_t truck) {
  static constexpr const char* kColours[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                                             "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return kColours[truck % std::size(kColours)];
}


}  // namespace convoy::plot
