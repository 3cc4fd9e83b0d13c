#include "checker.hpp"

#include <algorithm>
#include <cmath>

#include "convoy/world/geometry.hpp"
#include "convoy/world/world.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoy/sim/scenario.hpp"

namespace convoy::launch {

struct SimWorld::Scenario {
  sim::Scenario scenario;
};

SimWorld::SimWorld(const std::string& scenario_file)
    : scenario_(std::make_unique<Scenario>(Scenario{sim::load_scenario(scenario_file)})) {}

SimWorld::~SimWorld() = default;

const std::string& SimWorld::scenario_name() const { return scenario_->scenario.name; }

double SimWorld::target_speed_at(double t) const { return sim::target_speed_at(scenario_->scenario, t); }

double SimWorld::footprint_gap(const comms::TruthState& a, const comms::TruthState& b, double wheelbase_m) {
  // The simulated world's footprint, centred half a wheelbase ahead of the rear axle,
  // where the truth is.
  const world::TruckParams size;
  auto footprint = [&](const comms::TruthState& s) {
    const world::Vec2 f(std::cos(s.yaw), std::sin(s.yaw));
    return world::Box{world::Vec2(s.px, s.py) + 0.5 * wheelbase_m * f, s.yaw, 0.5 * size.length, 0.5 * size.width};
  };
  return world::distance(footprint(a), footprint(b));
}

ConvoyChecker::ConvoyChecker(const SimWorld& world, const CheckerParams& params)
    : world_(world),
      params_(params),
      decel_mps2_(world::TruckParams{}.decel_max),  // the world's braking limit on a dry floor
      truth_(static_cast<std::size_t>(params.trucks) + 1),
      max_speed_(static_cast<std::size_t>(params.trucks) + 1, 0.0) {}

comms::TruthState ConvoyChecker::follow_motor_controller(comms::TruthState s, double age_s, double command_timeout_s,
                                                         double decel_mps2, double wheelbase_m) {
  if (!std::isfinite(s.px) || !std::isfinite(s.py) || !std::isfinite(s.yaw) || !std::isfinite(s.speed) ||
      !std::isfinite(s.steer) || !(wheelbase_m > 0.0)) {
    return s;  // nothing to move it by
  }
  constexpr double kStep = 0.005;  // the world's physics step
  const double curvature = std::tan(s.steer) / wheelbase_m;
  s.speed = std::max(0.0, s.speed);
  for (double tau = 0.0; tau < age_s;) {
    const bool braking = tau >= command_timeout_s;
    if (braking && s.speed <= 0.0) break;  // standing: nothing changes any more
    double h = std::min(kStep, age_s - tau);
    if (!braking) h = std::min(h, command_timeout_s - tau);  // the timeout falls on a step boundary
    const double v1 = braking ? std::max(0.0, s.speed - decel_mps2 * h) : s.speed;
    // Within a braking step the truck may stand before its end: the distance is v^2 / 2a then.
    const double dist = braking && v1 <= 0.0 ? s.speed * s.speed / (2.0 * decel_mps2) : 0.5 * (s.speed + v1) * h;
    const double yaw_mid = s.yaw + 0.5 * curvature * dist;
    s.px += dist * std::cos(yaw_mid);
    s.py += dist * std::sin(yaw_mid);
    s.yaw += curvature * dist;
    s.speed = v1;
    tau += h;
  }
  return s;
}

void ConvoyChecker::look(comms::DdsLink& truth_topic, double t) {
  const std::int64_t now = runtime::now_ns();  // truth is stamped on the host's monotonic clock
  read_truth(truth_topic, now, t);
  check_now(now, t);
}

void ConvoyChecker::look_at(const comms::TruthState* samples, int n, std::int64_t now, double t) {
  for (int k = 0; k < n; ++k) {
    if (samples[k].truck >= 1 && samples[k].truck <= params_.trucks) take_sample(samples[k], now, t);
  }
  check_now(now, t);
}

void ConvoyChecker::check_now(std::int64_t now, double t) {
  // A look long after the last one: the launcher itself was stopped (the host was), and
  // every truck's newest sample is old for that reason alone. No silence begins on it.
  const bool looking = last_look_ns_ != 0 && now - last_look_ns_ <= static_cast<std::int64_t>(kSilentAfterS * 1e9);
  last_look_ns_ = now;
  if (!all_seen()) return;
  estimate_now(now, t, looking);
  check_footprints(t);
  accumulate_metrics(t);
}

void ConvoyChecker::read_truth(comms::DdsLink& truth_topic, std::int64_t now, double t) {
  const int max = static_cast<int>(buf_.size());
  for (int n = truth_topic.take_truth(buf_.data(), max); n > 0; n = truth_topic.take_truth(buf_.data(), max)) {
    for (int k = 0; k < n; ++k) {
      const auto& s = buf_[static_cast<std::size_t>(k)];
      if (s.truck < 1 || s.truck > params_.trucks) continue;
      take_sample(s, now, t);
    }
  }
}

// A sample newer than the newest replaces it. Within a silence it is also compared with
// the model: a stopped process's world catches up after SIGCONT and publishes samples
// dated within the silence; the first sample that is live again (no older than
// kSilentAfterS) ends it.
void ConvoyChecker::take_sample(const comms::TruthState& s, std::int64_t now, double t) {
  TruthTrack& tt = truth_[s.truck];
  if (tt.seen && s.sample_time_ns <= tt.last.sample_time_ns) return;  // a repeat or older
  const auto silent_after_ns = static_cast<std::int64_t>(kSilentAfterS * 1e9);
  if (tt.silent) {
    if (s.sample_time_ns <= tt.base.sample_time_ns + silent_after_ns) {
      tt.base = s;  // sampled before the silence, heard late: the model starts from it
    } else {
      const double age = static_cast<double>(s.sample_time_ns - tt.base.sample_time_ns) * 1e-9;
      const comms::TruthState m =
          follow_motor_controller(tt.base, age, params_.command_timeout_s, decel_mps2_, params_.wheelbase_m);
      const double error = std::hypot(m.px - s.px, m.py - s.py);
      if (std::isfinite(error)) {
        tt.current.model_error_m = std::max(tt.current.model_error_m.value_or(0.0), error);
        ++tt.current.samples_compared;
        max_model_error_ = std::max(max_model_error_.value_or(0.0), error);
      }
    }
    if (now - s.sample_time_ns <= silent_after_ns) {
      tt.current.to_s = launch_time(s.sample_time_ns, now, t);
      tt.silent = false;
      if (tt.slot) silences_[*tt.slot] = tt.current;
    }
  }
  tt.seen = true;
  tt.last = s;
  if (std::isfinite(s.speed)) max_speed_[s.truck] = std::max(max_speed_[s.truck], s.speed);
}

bool ConvoyChecker::all_seen() const {
  for (int i = 1; i <= params_.trucks; ++i) {
    if (!truth_[static_cast<std::size_t>(i)].seen) return false;
  }
  return true;
}

// Every truck at `now`: its newest sample moved over its age by the model. A sample older
// than kSilentAfterS begins a silence (when the checker itself has been looking).
void ConvoyChecker::estimate_now(std::int64_t now, double t, bool may_open_silences) {
  for (int i = 1; i <= params_.trucks; ++i) {
    TruthTrack& tt = truth_[static_cast<std::size_t>(i)];
    const double age = std::max(0.0, static_cast<double>(now - tt.last.sample_time_ns) * 1e-9);
    if (age > kSilentAfterS && !tt.silent && may_open_silences) {
      tt.silent = true;
      tt.base = tt.last;
      tt.current = Silence{};
      tt.current.truck = i;
      tt.current.from_s = launch_time(tt.last.sample_time_ns, now, t);
      tt.slot.reset();
      if (silences_.size() < kMaxSilences) {
        tt.slot = silences_.size();
        silences_.push_back(tt.current);
      } else {
        ++silences_dropped_;
      }
    }
    tt.estimate = follow_motor_controller(tt.last, age, params_.command_timeout_s, decel_mps2_, params_.wheelbase_m);
  }
}

void ConvoyChecker::check_footprints(double t) {
  for (int i = 1; i <= params_.trucks; ++i) {
    for (int j = i + 1; j <= params_.trucks; ++j) {
      TruthTrack& a = truth_[static_cast<std::size_t>(i)];
      TruthTrack& b = truth_[static_cast<std::size_t>(j)];
      const double d = SimWorld::footprint_gap(a.estimate, b.estimate, params_.wheelbase_m);
      if (j == i + 1) {
        min_gap_ = std::min(min_gap_, d);
        for (TruthTrack* silent : {&a, &b}) {
          if (silent->silent) silent->current.min_gap_m = std::min(silent->current.min_gap_m.value_or(1e300), d);
        }
      }
      const bool touch = d <= 0.0;
      const auto key = std::make_pair(i, j);
      // One collision per contact, however long the two stay touching.
      if (touch && !touching_.count(key)) {
        ++collisions_;
        touching_.insert(key);
        std::string entry = "t=" + std::to_string(t) + " trucks " + std::to_string(i) + "-" + std::to_string(j);
        if (a.silent || b.silent) {
          entry += " (modelled: truck " + std::to_string(a.silent ? i : j) + (a.silent && b.silent ? " and " + std::to_string(j) : "") + " silent)";
        }
        collision_log_.push_back(entry);
      } else if (!touch) {
        touching_.erase(key);
      }
    }
  }
}

double ConvoyChecker::centre_distance(int a, int b) const {
  const auto& x = truth_[static_cast<std::size_t>(a)].estimate;
  const auto& y = truth_[static_cast<std::size_t>(b)].estimate;
  return std::hypot(x.px - y.px, x.py - y.py);
}

// The paper's metrics (section 6, as convoy-sim computes them, on rear-axle distances)
// while the whole convoy is up: before the first fault.
void ConvoyChecker::accumulate_metrics(double t) {
  const int n = params_.trucks;
  if (!(t < params_.metrics_until && n >= 2)) return;
  const double d_desired = params_.k_min_gap + params_.lambda1 * world_.target_speed_at(t);
  for (int i = 2; i <= n; ++i) {
    const double gap = centre_distance(i - 1, i);
    em2_sum_ += std::abs(gap - d_desired);
    ++em2_n_;
    if (n >= 3) {
      em1_sum_ += i < n ? std::abs(centre_distance(i - 1, i + 1) / 2.0 - gap)
                        : std::abs(centre_distance(n - 2, n) / 2.0 - centre_distance(n - 1, n));
      ++em1_n_;
    }
  }
}

CheckSummary ConvoyChecker::summary() const {
  CheckSummary s;
  s.collisions = collisions_;
  s.collision_log = collision_log_;
  if (min_gap_ < 1e299) s.min_gap_m = min_gap_;
  if (em1_n_) s.em1_mean = em1_sum_ / static_cast<double>(em1_n_);
  if (em2_n_) s.em2_mean = em2_sum_ / static_cast<double>(em2_n_);
  s.max_speed_mps = max_speed_;
  s.silences = silences_;
  for (const auto& tt : truth_) {  // the ones still silent: as far as they got
    if (tt.silent && tt.slot) s.silences[*tt.slot] = tt.current;
  }
  s.silences_dropped = silences_dropped_;
  s.silent_model_error_m = max_model_error_;
  return s;
}

}  // namespace convoy::launch
