#include "convoy/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace convoy::world {

const char* to_string(Ground g) {
  switch (g) {
    case Ground::kNormal: return "normal";
    case Ground::kPuddle: return "puddle";
    case Ground::kCarpet: return "carpet";
    case Ground::kStones: return "stones";
    case Ground::kBrokenFloor: return "broken_floor";
  }
  return "unknown";
}

GroundProperties properties(Ground g) {
  switch (g) {
    case Ground::kNormal: return {1.0, 0.0, 0.05, 0.01};
    case Ground::kPuddle: return {0.55, 0.3, 0.3, 0.05};   // slippery: little traction
    case Ground::kCarpet: return {0.9, 1.0, 0.2, 0.02};    // drag
    case Ground::kStones: return {0.8, 0.4, 1.0, 0.15};    // bumps: longitudinal and yaw kicks
    case Ground::kBrokenFloor: return {0.7, 0.6, 1.2, 0.2};
  }
  return {};
}

World::World(const WorldParams& params, std::vector<TruckParams> trucks, std::vector<TruckTruth> initial)
    : params_(params), trucks_(std::move(trucks)), truth_(std::move(initial)), rng_(params.seed) {
  if (trucks_.size() != truth_.size()) throw std::invalid_argument("World: truck params and initial states differ in count");
  if (!(params_.dt > 0.0)) throw std::invalid_argument("World: dt must be positive");
  const std::size_t n = truth_.size();
  cmd_.assign(n, VehicleCommand{});
  cmd_t_.assign(n, -1.0);
  touching_.assign(n, std::vector<bool>(n + params_.walls.size() + params_.columns.size(), false));
}

void World::command(int i, const VehicleCommand& cmd) {
  VehicleCommand c = cmd;
  // The motor controller refuses non-finite setpoints and holds its previous command.
  if (!std::isfinite(c.speed) || !std::isfinite(c.steer)) return;
  c.speed = std::max(0.0, c.speed);
  cmd_[i] = c;
  cmd_t_[i] = t_;
}

bool World::command_timed_out(int i) const {
  return cmd_t_[i] >= 0.0 && t_ - cmd_t_[i] > trucks_[i].command_timeout_s;
}

Ground World::ground_at(const Vec2& p) const {
  for (const auto& z : params_.ground) {
    if (p.x() >= z.min.x() && p.x() <= z.max.x() && p.y() >= z.min.y() && p.y() <= z.max.y()) return z.kind;
  }
  return Ground::kNormal;
}

Box World::footprint(int i) const {
  const TruckTruth& s = truth_[i];
  const TruckParams& p = trucks_[i];
  const Vec2 f(std::cos(s.yaw), std::sin(s.yaw));
  return {Vec2(s.px, s.py) + 0.5 * p.wheelbase * f, s.yaw, 0.5 * p.length, 0.5 * p.width};
}

void World::physics_step(double dt) {
  for (std::size_t i = 0; i < truth_.size(); ++i) {
    TruckTruth& s = truth_[i];
    const TruckParams& p = trucks_[i];
    const GroundProperties g = properties(ground_at({s.px, s.py}));
    // Speed loop: first-order lag toward the (capped) setpoint, within traction. After the
    // command timeout the motor controller brakes at its limit (setpoint 0).
    const bool timed_out = command_timed_out(static_cast<int>(i));
    const double target = std::min(cmd_[i].speed, p.speed_cap);
    double accel = timed_out ? -p.decel_max : (target - s.v) / p.speed_tau;
    accel = std::clamp(accel, -p.decel_max * g.grip, p.accel_max * g.grip);
    accel += g.accel_sigma * normal_(rng_) - (s.v > 0.05 ? g.drag : 0.0);
    s.v = std::max(0.0, s.v + accel * dt);
    // Servo: first-order lag with a rate limit.
    const double steer_target = std::clamp(cmd_[i].steer, -p.steer_max, p.steer_max);
    const double rate = std::clamp((steer_target - s.steer) / p.steer_tau, -p.steer_rate_max, p.steer_rate_max);
    s.steer += rate * dt;
    // Kinematics with grip: a slippery floor cannot deliver the full yaw rate (understeer).
    const double yaw_rate = s.v * std::tan(s.steer) / p.wheelbase;
    const double lat_limit = 9.81 * 0.9 * g.grip;  // lateral acceleration the tyres hold
    const double yaw_rate_max = s.v > 0.1 ? lat_limit / s.v : 1e9;
    const double yr = std::clamp(yaw_rate, -yaw_rate_max, yaw_rate_max) + g.yaw_sigma * normal_(rng_) * std::min(1.0, s.v);
    s.yaw += yr * dt;
    s.px += s.v * std::cos(s.yaw) * dt;
    s.py += s.v * std::sin(s.yaw) * dt;
  }
}

void World::advance(double duration) {
  const int steps = std::max(1, static_cast<int>(std::lround(duration / params_.dt)));
  for (int k = 0; k < steps; ++k) {
    physics_step(params_.dt);
    t_ += params_.dt;
    detect_collisions();
  }
}

OdometryReading World::odometry(int i) {
  const TruckTruth& s = truth_[i];
  const TruckParams& p = trucks_[i];
  OdometryReading o;
  o.t = t_;
  o.px = s.px + p.odom_pos_sigma * normal_(rng_);
  o.py = s.py + p.odom_pos_sigma * normal_(rng_);
  o.yaw = s.yaw + p.odom_yaw_sigma * normal_(rng_);
  o.v = std::max(0.0, s.v + p.odom_speed_sigma * normal_(rng_));
  return o;
}

MotorReading World::motor(int i) const { return {t_, truth_[i].v, truth_[i].steer}; }

void World::detect_collisions() {
  const int n = trucks();
  for (int i = 0; i < n; ++i) {
    const Box bi = footprint(i);
    const double ri = std::hypot(bi.half_length, bi.half_width);  // bounding circle
    std::vector<bool>& touch = touching_[i];
    // The name is built only when a contact starts.
    auto edge = [&](std::size_t slot, bool now, const char* kind, std::size_t index) {
      if (now && !touch[slot]) collisions_.push_back({t_, i + 1, std::string(kind) + " " + std::to_string(index + 1)});
      touch[slot] = now;
    };
    for (int j = i + 1; j < n; ++j) {
      const Box bj = footprint(j);
      const double centres = (bi.c - bj.c).norm();
      const double rj = std::hypot(bj.half_length, bj.half_width);
      // Far apart: the box distance is needed only for the consecutive pair's min gap.
      if (centres > ri + rj && j != i + 1) {
        touch[static_cast<std::size_t>(j)] = false;
        continue;
      }
      const double d = distance(bi, bj);
      if (j == i + 1) min_gap_ = std::min(min_gap_, d);
      edge(static_cast<std::size_t>(j), d <= 0.0, "truck", static_cast<std::size_t>(j));
    }
    for (std::size_t w = 0; w < params_.walls.size(); ++w) {
      edge(n + w, intersects(bi, params_.walls[w]), "wall", w);
    }
    for (std::size_t c = 0; c < params_.columns.size(); ++c) {
      const bool near = (bi.c - params_.columns[c].c).norm() <= ri + params_.columns[c].r;
      edge(n + params_.walls.size() + c, near && intersects(bi, params_.columns[c]), "column", c);
    }
  }
}

}  // namespace convoy::world
