// The mock HAL backend: the lifecycle, the real VESC drivers against the simulated VESC
// over the socketpair, the devices over the simulated world, the factory. The world is
// stepped by hand (step_world), without its thread.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmath>

#include "convoy/hal/factory.hpp"
#include "convoy/hal/mock/mock_backend.hpp"
#include "convoy/hal/mock/sim_vesc.hpp"
#include "convoy/hal/socketcan/can_bus.hpp"
#include "convoy/hal/socketcan/vesc_codec.hpp"

namespace {

using namespace convoy;
using hal::HalStatus;
using hal::ReturnType;

hal::BackendConfig config() {
  hal::BackendConfig c;
  c.steer_max = 0.45;
  hal::SimulatedTruck t;
  t.world.seed = 7;
  t.start = {1.0, 2.0, 0.5, 0.0, 0.0};
  c.simulated = t;
  return c;
}

TEST(MockBackend, RefusesToConfigureWithoutAWorldAndSaysWhy) {
  hal::mock::MockBackend b;
  EXPECT_EQ(b.configure(hal::BackendConfig{}), ReturnType::kError);
  EXPECT_NE(b.error().find("no simulated world"), std::string::npos) << b.error();
  EXPECT_EQ(b.activate(0), ReturnType::kError);  // not configured
}

TEST(MockBackend, DevicesReadTheWorldOncePerStepAndCommandsMoveIt) {
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(config()), ReturnType::kOk);
  hal::Odometry o;
  ASSERT_EQ(b.odometry().read(o), HalStatus::kOk);  // the start, before any step
  EXPECT_DOUBLE_EQ(o.px, 1.0);
  EXPECT_DOUBLE_EQ(o.yaw, 0.5);
  EXPECT_EQ(b.odometry().read(o), HalStatus::kNoData);  // nothing new yet
  hal::MotorStatus m;
  EXPECT_EQ(b.motor().read(m), HalStatus::kNoData);  // no STATUS from the VESC yet
  // Commands go out as CAN frames every period and the devices are read, as hal_io does.
  hal::ImuSample imu;
  int imu_samples = 0;
  for (int k = 0; k < 600; ++k) {  // 3 s of physics
    ASSERT_EQ(b.motor().command_speed(2.0), HalStatus::kOk);
    ASSERT_EQ(b.steering().command_angle(0.2), HalStatus::kOk);
    b.step_world();
    (void)b.motor().read(m);
    imu_samples += b.imu().read(imu) == HalStatus::kOk;  // MIP packets over the pty
  }
  EXPECT_EQ(imu_samples, 600);
  ASSERT_EQ(b.odometry().read(o), HalStatus::kOk);
  EXPECT_NEAR(o.t, 3.0, 1e-9);
  hal::SteeringStatus s;
  ASSERT_EQ(b.motor().read(m), HalStatus::kOk);
  ASSERT_EQ(b.steering().read(s), HalStatus::kOk);
  EXPECT_NEAR(m.speed, 2.0, 0.05);
  EXPECT_NEAR(s.angle, 0.2, 0.01);
  // Turning at 2 m/s with 0.2 rad on a 0.33 m wheelbase: yaw rate v tan(delta) / L, in
  // the body frame (z up) after the device's z-down frame, gravity gone.
  EXPECT_NEAR(imu.gyro[2], 2.0 * std::tan(0.2) / 0.33, 0.1);
  EXPECT_NEAR(imu.accel[1], 2.0 * 2.0 * std::tan(0.2) / 0.33, 0.3);  // v * yaw rate, to the left
  EXPECT_NEAR(imu.accel[2], 0.0, 1e-3);
  hal::GroundTruth truth;
  ASSERT_TRUE(b.truth(truth));
  EXPECT_NEAR(truth.v, 2.0, 0.05);
}

TEST(MockBackend, RefusesCommandsAMotorControllerWouldRefuse) {
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(config()), ReturnType::kOk);
  EXPECT_EQ(b.motor().command_speed(NAN), HalStatus::kFault);
  EXPECT_EQ(b.motor().command_speed(-1.0), HalStatus::kFault);
  EXPECT_EQ(b.steering().command_angle(INFINITY), HalStatus::kFault);
  for (int k = 0; k < 200; ++k) b.step_world();
  hal::MotorStatus m;
  ASSERT_EQ(b.motor().read(m), HalStatus::kOk);
  EXPECT_LT(std::abs(m.speed), 0.01);  // none of them reached the world (only ground noise)
  EXPECT_EQ(b.link()->counters().refused_commands.load(), 3u);
}

// The simulated VESC plays a bus-off: the driver loses the link, brakes, and gets it
// back by itself after the restart.
TEST(MockBackend, AnInjectedBusOffLosesTheLinkAndTheRestartBringsItBack) {
  hal::BackendConfig c = config();
  c.simulated->bus_off_at_s = 1.0;
  c.simulated->bus_off_for_s = 0.5;
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(c), ReturnType::kOk);
  hal::MotorStatus m;
  std::uint32_t faults_at_1_2 = 0, faults_at_2 = 1;
  for (int k = 1; k <= 400; ++k) {  // 2 s
    (void)b.motor().command_speed(1.0);
    b.step_world();
    if (b.motor().read(m) != HalStatus::kOk) continue;
    if (k == 240) faults_at_1_2 = m.faults;
    if (k == 400) faults_at_2 = m.faults;
  }
  EXPECT_EQ(faults_at_1_2, hal::fault::kLink);
  EXPECT_EQ(faults_at_2, 0u);
  EXPECT_EQ(b.link()->counters().link_lost.load(), 1u);
  EXPECT_GT(b.link()->counters().brake_commands.load(), 0u);
}

TEST(MockBackend, TheWorldThreadStepsInRealTimeAndStops) {
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(config()), ReturnType::kOk);
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t now = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  ASSERT_EQ(b.activate(now), ReturnType::kOk);
  timespec wait{0, 200'000'000};
  nanosleep(&wait, nullptr);
  EXPECT_EQ(b.deactivate(), ReturnType::kOk);
  hal::Odometry o;
  ASSERT_EQ(b.odometry().read(o), HalStatus::kOk);
  EXPECT_GT(o.t, 0.1);   // it ran...
  EXPECT_LT(o.t, 2.0);   // ...on the clock, not as fast as it could
  hal::Odometry again;
  EXPECT_EQ(b.odometry().read(again), HalStatus::kNoData);  // and stopped
}

std::int64_t monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The VESC's own command timeout (vesc.command_timeout_ms): the last setpoint holds that
// long after the last command, then the motor brakes the truck to a stand at the
// vehicle's deceleration limit. Servo commands alone do not keep it going.
TEST(MockBackend, TheVescsOwnTimeoutBrakesASilentTruckAfterTheConfiguredTime) {
  hal::BackendConfig c = config();
  c.simulated->start = {0.0, 0.0, 0.0, 4.0, 0.0};
  c.vesc.command_timeout_ms = 300.0;
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(c), ReturnType::kOk);
  for (int k = 0; k < 200; ++k) {  // 1 s at 4 m/s
    ASSERT_EQ(b.motor().command_speed(4.0), HalStatus::kOk);
    b.step_world();
  }
  hal::GroundTruth at_last{}, g{};
  ASSERT_TRUE(b.truth(at_last));
  EXPECT_NEAR(at_last.v, 4.0, 0.05);
  double braking_from = -1.0, standing_from = -1.0;
  for (int k = 1; k <= 400; ++k) {  // 2 s of silence on the motor, the servo still commanded
    ASSERT_EQ(b.steering().command_angle(0.0), HalStatus::kOk);
    b.step_world();
    ASSERT_TRUE(b.truth(g));
    if (braking_from < 0.0 && g.v < 3.9) braking_from = g.t - at_last.t;
    if (standing_from < 0.0 && g.v < 0.01) standing_from = g.t - at_last.t;
  }
  EXPECT_GT(braking_from, 0.3);   // the timeout...
  EXPECT_LT(braking_from, 0.33);  // ...and at once at the decel limit (6 m/s^2: 0.1 m/s in 17 ms)
  EXPECT_GT(standing_from, 0.3 + 4.0 / 6.0);
  // The speed loop's last bit is exponential (0.15 s): from 0.9 m/s to 0.01 m/s takes 0.67 s.
  EXPECT_LT(standing_from, 0.3 + 3.1 / 6.0 + 0.8);
  // 1.2 m coasting, then 4^2 / (2 x 6) = 1.33 m of braking: what convoy-launch's checker assumes.
  EXPECT_NEAR(std::hypot(g.px - at_last.px, g.py - at_last.py), 1.2 + 16.0 / 12.0, 0.15);
}

// A frame is taken by the physics step it arrived in: a world catching up on a backlog
// (its process was stopped) must not apply a command sent after the resume to the past.
TEST(SimVesc, AFrameWaitsForTheStepItArrivedIn) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds), 0);
  const config::VescParams p;
  hal::mock::SimVesc vesc(fds[1], p, 0.45, "");
  hal::socketcan::CanBus driver(fds[0]);
  const hal::vesc::Drivetrain d{p.gear_ratio, p.wheel_radius_m, p.motor_pole_pairs};
  const auto rpm = hal::vesc::set_rpm(static_cast<std::uint8_t>(p.id), hal::vesc::erpm_from_speed(d, 3.0));
  ASSERT_TRUE(rpm.has_value());
  const std::int64_t before_send = monotonic_now();
  ASSERT_EQ(driver.send(*rpm), HalStatus::kOk);
  // The step being simulated ended before the frame was sent: it waits...
  EXPECT_DOUBLE_EQ(vesc.step(0.0, 0.0, 0.005, before_send - 1'000'000'000).speed, 0.0);
  EXPECT_DOUBLE_EQ(vesc.step(0.005, 0.0, 0.005, before_send - 1'000).speed, 0.0);
  EXPECT_EQ(vesc.commands(), 0u);
  // ...for the step it arrived in.
  EXPECT_NEAR(vesc.step(0.010, 0.0, 0.005, monotonic_now()).speed, 3.0, 1e-3);  // ERPM is whole
  EXPECT_EQ(vesc.commands(), 1u);
  close(fds[0]);
  close(fds[1]);
}

// A process stopped for 3 s (SIGSTOP), or a host that busy: the world thread simulates
// every step it missed, so the world's clock stays the mission clock (it used to catch
// up one second and skip the rest), and a command sent now acts now, not in the past
// it is catching up on. Here the world starts 3 s late and the command is sent at once.
TEST(MockBackend, AfterAStallTheWorldSimulatesEveryMissedStepWithTheCommandsOfItsTime) {
  hal::mock::MockBackend b;
  ASSERT_EQ(b.configure(config()), ReturnType::kOk);
  const std::int64_t epoch = monotonic_now() - 3'000'000'000;  // 3 s late
  ASSERT_EQ(b.motor().command_speed(4.0), HalStatus::kOk);  // arrives at world time 3 s
  ASSERT_EQ(b.activate(epoch), ReturnType::kOk);
  timespec wait{0, 300'000'000};
  nanosleep(&wait, nullptr);
  EXPECT_EQ(b.deactivate(), ReturnType::kOk);
  hal::Odometry o;
  ASSERT_EQ(b.odometry().read(o), HalStatus::kOk);
  EXPECT_GT(o.t, 3.0);
  EXPECT_LT(o.t, 4.0);
  hal::GroundTruth g;
  ASSERT_TRUE(b.truth(g));
  // Standing until 3 s, then at most (t - 3) s at 4 m/s^2; taken at world time 0, the
  // command would have driven it more than 10 m.
  EXPECT_LT(g.px - 1.0, 0.5 * 4.0 * (o.t - 3.0) * (o.t - 3.0) + 0.05);
}

TEST(Factory, KnowsTheMockAndTheVescBackends) {
  ASSERT_EQ(hal::backend_names().size(), 2u);
  EXPECT_EQ(hal::backend_names()[0], "mock");
  EXPECT_EQ(hal::backend_names()[1], "vesc");
  for (const auto name : hal::backend_names()) {
    const auto b = hal::make_backend(name);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->name(), name);
  }
  EXPECT_EQ(hal::make_backend("socketcan"), nullptr);
}

}  // namespace

