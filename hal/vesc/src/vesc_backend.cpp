#include "convoy/hal/vesc/vesc_backend.hpp"

#include <time.h>
#include <unistd.h>

#include <array>

#include "convoy/hal/socketcan/open_socketcan.hpp"
#include "convoy/hal/clock.hpp"

namespace convoy::hal::vesc_backend {

namespace {

// Cyclone's receive thread: hand the estimator's sample to the odometry source.
void on_estimate(void* ctx, const comms::OdometrySample& s, std::int64_t recv_mono_ns) {
  static_cast<EstimatorOdometry*>(ctx)->offer(s, recv_mono_ns);
}

}  // namespace

HalStatus EstimatorOdometry::read(Odometry& out) { return read_at(out, monotonic_ns()); }

VescBackend::~VescBackend() { close(); }

void VescBackend::close() {
  estimator_.reset();  // first: its listener writes into the odometry source
  odometry_.reset();
  body_imu_.reset();
  imu_port_.reset();
  steering_.reset();
  vesc_motor_.reset();
  link_.reset();
  bus_.reset();
  if (can_fd_ >= 0) ::close(can_fd_);
  can_fd_ = -1;
}

ReturnType VescBackend::configure(const BackendConfig& config) {
  close();
  const socketcan::VescConfig vc = socketcan::vesc_config(config.vesc);
  if (!vesc::valid(vc.drive) || !vesc::valid(vc.servo)) return fail("vesc: invalid drive train or servo map (vesc.*)");
  const auto& d = config.devices;
  std::string error;
  const std::array<std::uint32_t, 1> ids{vc.vesc_id};
  can_fd_ = socketcan::open_socketcan(d.can_interface, ids, error);
  if (can_fd_ < 0) return fail(error);
  bus_ = std::make_unique<socketcan::CanBus>(can_fd_);
  bus_->set_tap(config.can_tap);
  link_ = std::make_unique<socketcan::VescLink>(*bus_, vc);
  vesc_motor_ = std::make_unique<socketcan::VescMotor>(*link_);
  steering_ = std::make_unique<socketcan::VescServo>(*link_);
  const int imu_fd = imu::open_serial(d.imu_device, d.imu_baud, error);
  if (imu_fd < 0) return fail(error);
  imu_port_ = std::make_unique<imu::SerialImu>(imu_fd, imu::SerialImuOptions{.stale_after_s = 0.1, .epoch_ns = 0, .owns_fd = true});
  body_imu_ = std::make_unique<imu::BodyFrameImu>(*imu_port_);
  odometry_ = std::make_unique<EstimatorOdometry>();
  comms::OdometryLinkConfig oc;
  oc.domain = static_cast<std::uint32_t>(d.odometry_domain);
  oc.topic = d.odometry_topic;
  oc.frame_id = d.odometry_frame;
  oc.child_frame_id = d.odometry_child_frame;
  oc.on_odometry = &on_estimate;
  oc.on_odometry_ctx = odometry_.get();
  try {
    estimator_ = std::make_unique<comms::OdometryLink>(oc);
  } catch (const std::exception& e) {
    return fail(std::string("odometry: ") + e.what());
  }
  return ReturnType::kOk;
}

ReturnType VescBackend::activate(std::int64_t epoch_ns) {
  if (!link_) return fail("vesc: activate before configure");
  link_->start(epoch_ns);
  imu_port_->set_epoch(epoch_ns);
  odometry_->start(epoch_ns);
  return ReturnType::kOk;
}

HalStatus VescBackend::Motor::read(MotorStatus& out) {
  const HalStatus s = b_.vesc_motor_->read(out);
  if (s == HalStatus::kOk) b_.wheel_speed_ = out.speed;
  b_.odometry_->set_motion(b_.wheel_speed_, b_.yaw_rate_);
  return s;
}

HalStatus VescBackend::Gyro::read(ImuSample& out) {
  const HalStatus s = b_.body_imu_->read(out);
  if (s == HalStatus::kOk) b_.yaw_rate_ = out.gyro[2];
  b_.odometry_->set_motion(b_.wheel_speed_, b_.yaw_rate_);
  return s;
}

std::vector<std::pair<std::string, double>> VescBackend::diagnostics() const {
  std::vector<std::pair<std::string, double>> d;
  if (link_) {
    const auto& c = link_->counters();
    d.emplace_back("commands", static_cast<double>(c.speed_commands.load()));
    d.emplace_back("brake_commands", static_cast<double>(c.brake_commands.load()));
    d.emplace_back("link_lost", static_cast<double>(c.link_lost.load()));
    d.emplace_back("status_frames", static_cast<double>(c.status_frames.load()));
  }
  if (odometry_) {
    d.emplace_back("odometry_samples", static_cast<double>(odometry_->counters().samples.load()));
    d.emplace_back("odometry_jumps", static_cast<double>(odometry_->counters().jumps.load()));
    d.emplace_back("odometry_stale", static_cast<double>(odometry_->counters().stale.load()));
  }
  return d;
}

}  // namespace convoy::hal::vesc_backend
