#pragma once
// The simulated physical world: every truck's vehicle, the ground and the obstacles.
// Physics only: no HAL types (hal/mock is the backend that turns this into devices, as
// ArduPilot's AP_HAL_SITL sits over SITL/SIM_Rover). Richer than the controller's model
// on purpose: first-order lag on speed and steering, a steering rate limit, a per-truck
// speed cap, ground zones that cut grip and add disturbance, odometry noise. Seeded: one
// seed gives one run, bit for bit. The radio link between trucks is radio_link.hpp.
// Not real-time: collisions are logged with names, containers grow.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "convoy/world/geometry.hpp"

namespace convoy::world {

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
  // The motor controller's own command timeout (the VESC's APPCONF_TIMEOUT_MSEC, 1 s by
  // default; hal/mock's simulated VESC runs the same): once commanded, a truck whose
  // commands stop for longer than this gets speed setpoint 0 and brakes at decel_max
  // (times the ground's grip) until a command comes again. The servo holds its angle.
  double command_timeout_s = 1.0;  // [s]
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

struct TruckTruth {
  double px = 0, py = 0, yaw = 0, v = 0, steer = 0;
};

// What a truck's speed loop and servo are told.
struct VehicleCommand {
  double speed = 0.0;  // [m/s]
  double steer = 0.0;  // [rad], positive turns left
};

// A noisy reading of a truck's pose and speed (what its estimator would report).
struct OdometryReading {
  double t = 0.0;  // world time [s]
  double px = 0, py = 0, yaw = 0, v = 0;
};

// What the motor controller and servo measure: wheel speed and steering angle.
struct MotorReading {
  double t = 0.0;  // world time [s]
  double speed = 0.0, steer = 0.0;
};

struct WorldParams {
  double dt = 0.005;  // physics step [s]
  std::uint64_t seed = 1;
  std::vector<Segment> walls;
  std::vector<Circle> columns;
  std::vector<GroundZone> ground;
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

  // A non-finite command is refused: the truck holds its previous one, and the refused
  // command does not count against the command timeout (it never reached the motor).
  void command(int i, const VehicleCommand& cmd);
  // Advances physics by `duration` in steps of params.dt, detecting collisions on the way.
  void advance(double duration);

  [[nodiscard]] OdometryReading odometry(int i);  // noisy, consumes random numbers
  [[nodiscard]] MotorReading motor(int i) const;
  [[nodiscard]] const TruckTruth& truth(int i) const { return truth_[i]; }
  [[nodiscard]] Box footprint(int i) const;
  [[nodiscard]] Ground ground_at(const Vec2& p) const;

  // The world's one random stream. The radio link draws its losses from it too, so one
  // seed fixes the whole run.
  [[nodiscard]] std::mt19937_64& rng() { return rng_; }

  [[nodiscard]] const std::vector<CollisionEvent>& collisions() const { return collisions_; }
  // Smallest footprint distance between consecutive trucks seen so far [m].
  [[nodiscard]] double min_gap() const { return min_gap_; }
  [[nodiscard]] const WorldParams& params() const { return params_; }
  [[nodiscard]] const TruckParams& truck_params(int i) const { return trucks_[i]; }
  // Truck i's commands have stopped for longer than its command_timeout_s: it is braking.
  [[nodiscard]] bool command_timed_out(int i) const;

 private:
  void physics_step(double dt);
  void detect_collisions();

  WorldParams params_;
  std::vector<TruckParams> trucks_;
  std::vector<TruckTruth> truth_;
  std::vector<VehicleCommand> cmd_;
  std::vector<double> cmd_t_;  // world time of each truck's last accepted command; < 0: never
  std::vector<std::vector<bool>> touching_;  // per truck: [trucks..., walls..., columns...]
  std::vector<CollisionEvent> collisions_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double t_ = 0.0;
  double min_gap_ = 1e300;
};

}  // namespace convoy::world
