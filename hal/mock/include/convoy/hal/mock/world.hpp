#pragma once
// The host-side simulated world: every truck's vehicle, the ground, the obstacles and the
// radio link between neighbours. Richer than the controller's model on purpose:
// first-order lag on speed and steering, a steering rate limit, a per-truck speed cap,
// ground zones that cut grip and add disturbance, odometry noise, message latency and
// loss. Seeded: one seed gives one run, bit for bit.
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "convoy/hal/mock/geometry.hpp"
#include "convoy/hal/types.hpp"

namespace convoy::hal::mock {

struct TruckParams {
  double wheelbase = 0.33;       // [m]
  double length = 0.57;          // footprint [m], centred half a wheelbase ahead of the rear axle
  double width = 0.30;           // [m]
  double speed_tau = 0.15;       // speed loop time constant [s]
  double steer_tau = 0.05;       // servo time constant [s]
  double steer_rate_max = 5.0;   // [rad/s]
  double steer_max = 0.45;       // [rad]
  double accel_max = 4.0;        // [m/s^2] traction limit on dry floor
  double decel_max = 6.0;        // [m/s^2]
  double speed_cap = 10.0;       // [m/s] this truck's top speed (e.g. 3 for a weak truck)
  double odom_pos_sigma = 0.02;  // [m]
  double odom_yaw_sigma = 0.005; // [rad]
  double odom_speed_sigma = 0.03;  // [m/s]
};

enum class Ground { kNormal, kPuddle, kCarpet, kStones, kBrokenFloor };
[[nodiscard]] const char* to_string(Ground g);

struct GroundProperties {
  double grip = 1.0;         // scales traction and achievable yaw rate
  double drag = 0.0;         // extra deceleration [m/s^2] at speed
  double accel_sigma = 0.0;  // random longitudinal disturbance [m/s^2]
  double yaw_sigma = 0.0;    // random yaw-rate disturbance [rad/s]
};
[[nodiscard]] GroundProperties properties(Ground g);

struct GroundZone {
  Ground kind = Ground::kNormal;
  Vec2 min{0, 0}, max{0, 0};  // axis-aligned rectangle [m]
};

struct LinkParams {
  double rate_hz = 50.0;   // each truck's publish rate
  double latency_s = 0.01; // one-way delay
  double drop = 0.0;       // probability that a message is lost
};

// The minimal neighbour state, as it crosses the link.
struct NeighbourMsg {
  int sender = 0;
  std::uint32_t seq = 0;
  double t_sample = 0.0;  // [s]
  double px = 0, py = 0, yaw = 0, v = 0, steer = 0, accel = 0;
};

struct TruckTruth {
  double px = 0, py = 0, yaw = 0, v = 0, steer = 0;
};

struct WorldParams {
  double dt = 0.005;  // physics step [s]
  std::uint64_t seed = 1;
  std::vector<Segment> walls;
  std::vector<Circle> columns;
  std::vector<GroundZone> ground;
  LinkParams link;
};

struct CollisionEvent {
  double t = 0.0;
  int truck = 0;
  std::string with;  // "truck 3", "wall 2", "column 5"
};

class World {
 public:
  World(const WorldParams& params, std::vector<TruckParams> trucks, std::vector<TruckTruth> initial);

  [[nodiscard]] int trucks() const { return static_cast<int>(truth_.size()); }
  [[nodiscard]] double time() const { return t_; }

  void command(int i, const ActuatorCommand& cmd);
  // Advances physics by `duration` in steps of params.dt, delivering messages and
  // detecting collisions on the way.
  void advance(double duration);

  [[nodiscard]] Odometry odometry(int i);  // noisy, consumes random numbers
  [[nodiscard]] MotorStatus motor(int i) const;
  [[nodiscard]] const TruckTruth& truth(int i) const { return truth_[i]; }
  [[nodiscard]] Box footprint(int i) const;
  [[nodiscard]] Ground ground_at(const Vec2& p) const;

  // Sends truck i's state to its neighbours i-1 and i+1, at most at the link's rate.
  void publish(const NeighbourMsg& msg);
  // The newest message from `sender` that has reached `receiver`, if any.
  [[nodiscard]] std::optional<NeighbourMsg> latest(int receiver, int sender) const;

  [[nodiscard]] const std::vector<CollisionEvent>& collisions() const { return collisions_; }
  // Smallest footprint distance between consecutive trucks seen so far [m].
  [[nodiscard]] double min_gap() const { return min_gap_; }
  [[nodiscard]] const WorldParams& params() const { return params_; }
  [[nodiscard]] const TruckParams& truck_params(int i) const { return trucks_[i]; }

 private:
  struct InFlight {
    double arrive = 0.0;
    NeighbourMsg msg;
  };
  struct Channel {  // one direction between two neighbours
    std::deque<InFlight> in_flight;
    std::optional<NeighbourMsg> delivered;
  };
  void physics_step(double dt);
  void deliver();
  void detect_collisions();
  Channel* channel(int from, int to);
  [[nodiscard]] const Channel* channel(int from, int to) const;

  WorldParams params_;
  std::vector<TruckParams> trucks_;
  std::vector<TruckTruth> truth_;
  std::vector<ActuatorCommand> cmd_;
  std::vector<double> next_publish_;
  std::vector<Channel> up_, down_;  // up_[i]: i -> i-1, down_[i]: i -> i+1
  std::vector<std::vector<bool>> touching_;  // per truck: [trucks..., walls..., columns...]
  std::vector<CollisionEvent> collisions_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  double t_ = 0.0;
  double min_gap_ = 1e300;
};

}  // namespace convoy::hal::mock
