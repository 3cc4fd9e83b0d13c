#include "convoy/hal/mock/mock_backend.hpp"

#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include "convoy/hal/clock.hpp"

namespace convoy::hal::mock {

namespace {
constexpr double kGyroSigma = 0.002;  // [rad/s]
constexpr double kAccelSigma = 0.05;  // [m/s^2]

}  // namespace

MockBackend::~MockBackend() {
  (void)deactivate();
  close_bus();
}

void MockBackend::close_bus() {
  lidar_.reset();
  imu_.reset();
  imu_port_.reset();
  pty_.reset();
  vesc_.reset();
  steering_.reset();
  motor_.reset();
  link_.reset();
  bus_.reset();
  for (int& fd : bus_fd_) {
    if (fd >= 0) close(fd);
    fd = -1;
  }
}

ReturnType MockBackend::configure(const BackendConfig& config) {
  if (running_.load()) return fail("mock: configure while active");
  if (!config.simulated) return fail("mock: no simulated world given (a scenario is needed for --hal mock)");
  config_ = config;
  const SimulatedTruck& s = *config.simulated;
  const auto& v = config.vesc;
  const socketcan::VescConfig vc = socketcan::vesc_config(v);
  if (!vesc::valid(vc.drive) || !vesc::valid(vc.servo)) return fail("mock: invalid drive train or servo map");
  close_bus();
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, bus_fd_) != 0) {
    return fail(std::string("mock: socketpair for the simulated CAN bus: ") + std::strerror(errno));
  }
  bus_ = std::make_unique<socketcan::CanBus>(bus_fd_[0]);
  bus_->set_tap(config.can_tap);
  link_ = std::make_unique<socketcan::VescLink>(*bus_, vc);
  motor_ = std::make_unique<socketcan::VescMotor>(*link_);
  steering_ = std::make_unique<socketcan::VescServo>(*link_);
  vesc_ = std::make_unique<SimVesc>(bus_fd_[1], v, s.truck.steer_max, s.can_capture);
  if (vesc_->capture_failed()) return fail("mock: " + s.can_capture + ": cannot open the CAN capture file");
  if (s.bus_off_at_s >= 0.0) vesc_->inject_bus_off(s.bus_off_at_s, s.bus_off_for_s);
  std::string error;
  pty_ = std::make_unique<imu::PtyImu>();
  if (!pty_->open(error)) return fail("mock: " + error);
  const int imu_fd = imu::open_serial(pty_->slave_path(), config.devices.imu_baud, error);
  if (imu_fd < 0) return fail("mock: " + error);
  imu_port_ = std::make_unique<imu::SerialImu>(imu_fd, imu::SerialImuOptions{.stale_after_s = 0.1, .epoch_ns = 0, .owns_fd = true});
  imu_ = std::make_unique<imu::BodyFrameImu>(*imu_port_);
  try {
    world_ = std::make_unique<world::World>(s.world, std::vector<world::TruckParams>{s.truck},
                                            std::vector<world::TruckTruth>{s.start});
  } catch (const std::exception& e) {
    return fail(std::string("mock: ") + e.what());
  }
  if (s.lidar_port != 0) {
    try {
      lidar_ = std::make_unique<SimVlp16>(sim_lidar_params(s), s.lidar_port, s.world.dt);
    } catch (const std::exception& e) {
      return fail(std::string("mock: ") + e.what());
    }
  }
  scene_ = {};
  imu_rng_.seed(s.world.seed ^ 0x1D0C5EEDull);
  previous_ = s.start;
  step_ = 0;
  // The first readings exist before the first step, so hal_io has a state at t = 0.
  Readings r;
  r.odom = {0.0, s.start.px, s.start.py, s.start.yaw, s.start.v};
  r.truth = {0.0, s.start.px, s.start.py, s.start.yaw, s.start.v, s.start.steer};
  r.step = ++step_;
  readings_.store(r);
  return ReturnType::kOk;
}

ReturnType MockBackend::activate(std::int64_t epoch_ns) {
  if (!world_) return fail("mock: activate before configure");
  if (running_.load()) return ReturnType::kOk;
  epoch_ns_ = epoch_ns;
  link_->start(epoch_ns);
  imu_port_->set_epoch(epoch_ns);
  running_.store(true);
  try {
    thread_ = std::thread([this] { run_world(); });
  } catch (const std::system_error& e) {
    running_.store(false);
    return fail(std::string("mock: cannot start the world thread: ") + e.what());
  }
  return ReturnType::kOk;
}

ReturnType MockBackend::deactivate() {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
  return ReturnType::kOk;
}

void MockBackend::run_world() {
  pthread_setname_np(pthread_self(), "sim_world");
  const double dt = world_->params().dt;
  const auto dt_ns = static_cast<std::int64_t>(std::llround(dt * 1e9));
  std::int64_t k = 1;  // the next step, which ends at epoch + k dt
  while (running_.load(std::memory_order_acquire)) {
    const std::int64_t wake = epoch_ns_ + k * dt_ns - 500'000;
    timespec ts{static_cast<time_t>(wake / 1'000'000'000), static_cast<long>(wake % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    // Late (the process was stopped, or the host busy): the truck drove on meanwhile, so
    // every missed step is simulated, with the commands the VESC had by then (its own
    // timeout brakes it). A second of physics per pass keeps deactivate() responsive;
    // the next pass starts at once. The world's clock stays the mission clock.
    const std::int64_t due = (monotonic_ns() + 500'000 - epoch_ns_) / dt_ns;
    for (int n = 0; k <= due && n < 200 && running_.load(std::memory_order_relaxed); ++k, ++n) {
      lidar_catching_up_ = due - k > kLidarMaxLagSteps;
      step_world_until(epoch_ns_ + k * dt_ns);
    }
    lidar_catching_up_ = false;
  }
}

void MockBackend::step_world_until(std::int64_t arrived_by_ns) {
  const double dt = world_->params().dt;
  const double t_prev = world_->time();
  const SimVescSetpoint set = vesc_->step(world_->time(), world_->truth(0).v, dt, arrived_by_ns);
  world_->command(0, {set.speed, set.steer});
  world_->advance(dt);
  ++step_;
  const world::TruckTruth& s = world_->truth(0);
  const world::OdometryReading o = world_->odometry(0);
  const double t = world_->time();
  Readings r;
  r.step = step_;
  r.odom = {o.t, o.px, o.py, o.yaw, o.v};
  const double yaw_rate = (s.yaw - previous_.yaw) / dt;
  // The IMU, as the device would stream it: body readings into its own frame, onto the pty.
  const double gyro[3] = {0.0, 0.0, yaw_rate + kGyroSigma * normal_(imu_rng_)};
  const double accel[3] = {(s.v - previous_.v) / dt + kAccelSigma * normal_(imu_rng_),
                           s.v * yaw_rate + kAccelSigma * normal_(imu_rng_), 0.0};
  double gyro_dev[3], accel_dev[3];
  imu::body_to_device(gyro, accel, gyro_dev, accel_dev);
  (void)pty_->write_sample(gyro_dev, accel_dev, t);
  r.truth = {t, s.px, s.py, s.yaw, s.v, s.steer};
  if (lidar_ && lidar_catching_up_) {
    lidar_steps_skipped_.fetch_add(1, std::memory_order_relaxed);
  } else if (lidar_) {
    step_lidar(t_prev, t, previous_, s);
  }
  previous_ = s;
  readings_.store(r);
}

void MockBackend::step_lidar(double t0, double t1, const world::TruckTruth& before, const world::TruckTruth& after) {
  const SimulatedTruck& sim = *config_.simulated;
  world::TruckTruth ego = after;
  ego.px = 0.5 * (before.px + after.px);
  ego.py = 0.5 * (before.py + after.py);
  ego.yaw = before.yaw + 0.5 * std::remainder(after.yaw - before.yaw, 2.0 * M_PI);
  const double t_mid = 0.5 * (t0 + t1);
  // A failed read (the host writing through every retry) keeps the previous scene.
  if (sim.others != nullptr) (void)sim.others->load(scene_);
  const world::TruckParams& dims = sim.truck;
  std::size_t boxes = 0;
  const int n = std::clamp(scene_.n, 0, kMaxSceneTrucks);
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
    const world::TruckTruth& o = scene_.truth[i];
    if (scene_.index[i] == config_.truck_index) continue;  // ourselves: the host leaves us out anyway
    if (!std::isfinite(o.px) || !std::isfinite(o.py) || !std::isfinite(o.yaw) || !std::isfinite(o.v) ||
        !std::isfinite(scene_.t[i])) {
      continue;
    }
    const double ahead = std::clamp(t_mid - scene_.t[i], -kMaxSceneExtrapolationS, kMaxSceneExtrapolationS);
    const world::Vec2 heading(std::cos(o.yaw), std::sin(o.yaw));
    const world::Vec2 rear_axle = world::Vec2(o.px, o.py) + o.v * ahead * heading;
    scene_boxes_[boxes++] = {rear_axle + 0.5 * dims.wheelbase * heading, o.yaw, 0.5 * dims.length, 0.5 * dims.width};
  }
  const world::WorldParams& w = world_->params();
  lidar_->step(t0, t1, ego, w.walls, w.columns, std::span<const world::Box>(scene_boxes_.data(), boxes));
}

bool MockBackend::truth(GroundTruth& out) {
  Readings r;
  if (!readings_.load(r)) return false;
  out = r.truth;
  return true;
}

std::vector<std::pair<std::string, double>> MockBackend::diagnostics() const {
  Readings r;
  (void)readings_.load(r);
  return {{"speed", r.truth.v},
          {"px", r.truth.px},
          {"py", r.truth.py},
          {"commands", link_ ? static_cast<double>(link_->counters().speed_commands.load()) : 0.0},
          {"brake_commands", link_ ? static_cast<double>(link_->counters().brake_commands.load()) : 0.0},
          {"link_lost", link_ ? static_cast<double>(link_->counters().link_lost.load()) : 0.0},
          {"vesc_commands_taken", vesc_ ? static_cast<double>(vesc_->commands()) : 0.0},
          {"last_command_speed", vesc_ ? vesc_->last_speed_command() : 0.0},
          {"collisions", world_ ? static_cast<double>(world_->collisions().size()) : 0.0},
          {"lidar_packets_sent", lidar_ ? static_cast<double>(lidar_->packets_sent()) : 0.0},
          {"lidar_send_errors", lidar_ ? static_cast<double>(lidar_->send_errors()) : 0.0},
          {"lidar_steps_skipped", static_cast<double>(lidar_steps_skipped_.load(std::memory_order_relaxed))}};
}

}  // namespace convoy::hal::mock
