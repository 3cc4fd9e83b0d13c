#include "string_gains.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace convoy::sim {

namespace {

// The amplitude of x's component at frequency f: its projection on sin and cos of
// 2 pi f t about its mean, on every stride-th sample (the frequency search's coarser look).
double amplitude(const std::vector<double>& t, const std::vector<double>& x, double f, std::size_t stride = 1) {
  const std::size_t n = x.size();
  if (n < 2) return 0.0;
  double mean = 0.0;
  std::size_t used = 0;
  for (std::size_t k = 0; k < n; k += stride, ++used) mean += x[k];
  mean /= static_cast<double>(used);
  double c = 0.0, sn = 0.0;
  for (std::size_t k = 0; k < n; k += stride) {
    const double w = 2.0 * M_PI * f * t[k];
    c += (x[k] - mean) * std::cos(w);
    sn += (x[k] - mean) * std::sin(w);
  }
  return 2.0 * std::hypot(c, sn) / static_cast<double>(used);
}

// The largest finite gain (a pair whose front truck did not move at the frequency has none).
double largest(const std::vector<double>& g) {
  double m = std::numeric_limits<double>::quiet_NaN();
  for (double x : g) {
    if (std::isfinite(x) && !(x <= m)) m = x;
  }
  return m;
}

}  // namespace

StringWindow::StringWindow(int trucks, double dt)
    : trucks_(trucks), dt_(dt), speed_(static_cast<std::size_t>(trucks)), gap_(static_cast<std::size_t>(trucks)) {}

void StringWindow::period(double t, double target) {
  t_.push_back(t);
  target_.push_back(target);
}

void StringWindow::truck(int i, double speed, double gap_error) {
  const auto u = static_cast<std::size_t>(i);
  speed_[u].push_back(speed);
  if (i > 0) gap_[u].push_back(gap_error);
}

void StringWindow::finish(RunResult& r) const {
  if (t_.size() < 4) return;
  // No excitation (a constant target): nothing to search.
  const auto [lo, hi] = std::minmax_element(target_.begin(), target_.end());
  if (*hi - *lo < 2.0 * kExcitationAmplitude) return;
  // The excitation: the frequency at which the leader's commanded speed has its largest
  // component, searched over whole and half numbers of periods in the window (one period
  // at the least) up to kMaxExcitationHz, on samples at least ten a period of it.
  const double span = t_.back() - t_.front() + dt_;
  const double f_max = std::min(kMaxExcitationHz, 0.1 / dt_);
  const auto stride = static_cast<std::size_t>(std::max(1.0, std::floor(1.0 / (10.0 * f_max * dt_))));
  double best_f = 0.0, best_a = 0.0;
  for (double cycles = 1.0; cycles / span <= f_max; cycles += 0.5) {
    const double a = amplitude(t_, target_, cycles / span, stride);
    if (a > best_a) {
      best_a = a;
      best_f = cycles / span;
    }
  }
  best_a = amplitude(t_, target_, best_f);  // every sample for the figures
  if (best_a < kExcitationAmplitude) return;
  r.excitation_hz = best_f;
  r.excitation_amplitude = best_a;
  r.leader_amplitude_ratio = amplitude(t_, speed_[0], best_f) / best_a;
  auto ratio = [&](const std::vector<double>& a, const std::vector<double>& b) {
    const double den = amplitude(t_, a, best_f);
    return den > 0.0 ? amplitude(t_, b, best_f) / den : std::numeric_limits<double>::quiet_NaN();
  };
  for (int i = 1; i < trucks_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    r.speed_gains.push_back(ratio(speed_[u - 1], speed_[u]));
    if (i >= 2) r.string_gains.push_back(ratio(gap_[u - 1], gap_[u]));
  }
  r.speed_gain_max = largest(r.speed_gains);
  r.string_gain_max = largest(r.string_gains);
}

}  // namespace convoy::sim
