// The station's joystick (app/station): the mapping from evdev events to truck 1's
// joystick command, its YAML file, the reader loop and the device.
//
// What is real here and what is recorded: this machine has no /dev/input and no
// /dev/uinput. The mapping (JoystickMap) is fed sequences of struct input_event written
// out below as an xpad pad (Xbox 360/One, Logitech F710 in XInput mode) sends them:
// sticks in [-32768, 32767], frames closed by SYN_REPORT. They are not captured from a
// device. The reader loop (pump) runs on the same kind of records written as raw
// struct input_event into a pipe, the format read(2) returns from /dev/input/eventN,
// through a small test source, not through libevdev (libevdev asks the kernel for the
// device's capabilities with ioctls a pipe does not answer). EvdevJoystick, the libevdev
// part, is tested on the paths that need no device (a missing path, a file that is not
// an evdev device, no device to pick) and, where /dev/uinput exists, on a uinput pad
// (JoystickUinput.*, skipped and shown skipped otherwise).
#include <fcntl.h>
#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "convoy/config/config_error.hpp"
#include "convoy/station/joystick_config.hpp"
#include "convoy/station/joystick_device.hpp"
#include "convoy/station/joystick_map.hpp"
#include "convoy/station/send_policy.hpp"

namespace {

using convoy::config::ConfigError;
using convoy::station::AxisRange;
using convoy::station::EventSource;
using convoy::station::EvdevJoystick;
using convoy::station::JoyCommand;
using convoy::station::JoystickError;
using convoy::station::JoystickMap;
using convoy::station::JoystickMapping;
using State = JoystickMap::State;
using Lost = JoystickMap::Lost;

constexpr AxisRange kXpad{-32768, 32767};
constexpr double kEps = 1e-9;

input_event ev(std::uint16_t type, std::uint16_t code, std::int32_t value) {
  input_event e{};
  e.type = type;
  e.code = code;
  e.value = value;
  return e;
}
input_event syn() { return ev(EV_SYN, SYN_REPORT, 0); }
input_event dropped() { return ev(EV_SYN, SYN_DROPPED, 0); }
input_event abs(std::uint16_t code, std::int32_t v) { return ev(EV_ABS, code, v); }
input_event key(std::uint16_t code, std::int32_t v) { return ev(EV_KEY, code, v); }

// The shipped mapping's shape: speed ABS_Y inverted (up is the minimum), steering ABS_RX
// inverted (right is the maximum, positive steering is left), dead-man BTN_TL.
JoystickMapping mapping() {
  JoystickMapping m;
  m.speed = {ABS_Y, true, 2.0};
  m.steer = {ABS_RX, true, 0.45};
  m.deadman = BTN_TL;
  m.dead_zone = 0.1;
  m.timeout_s = 0.5;
  return m;
}

// Feeds a recorded sequence, all at time t.
void play(JoystickMap& map, const std::vector<input_event>& events, double t) {
  for (const auto& e : events) (void)map.feed(e, t);
}

TEST(JoystickMap, DeflectionIsCentredScaledAndClampedWithTheDeadZoneRemoved) {
  EXPECT_NEAR(JoystickMap::deflection(32767, kXpad, false, 0.0), 1.0, kEps);
  EXPECT_NEAR(JoystickMap::deflection(-32768, kXpad, false, 0.0), -1.0, kEps);
  EXPECT_NEAR(JoystickMap::deflection(-32768, kXpad, true, 0.0), 1.0, kEps);
  EXPECT_NEAR(JoystickMap::deflection(0, kXpad, false, 0.0), 0.0, 1e-4);
  // Dead zone 0.1: 10 % of the half range is centred, the rest rescaled to reach 1.
  EXPECT_EQ(JoystickMap::deflection(3000, kXpad, false, 0.1), 0.0);
  EXPECT_EQ(JoystickMap::deflection(-3000, kXpad, false, 0.1), 0.0);
  const double half = (32767.0 + 32768.0) / 2.0, centre = -0.5;
  EXPECT_NEAR(JoystickMap::deflection(static_cast<std::int32_t>(centre + 0.55 * half), kXpad, false, 0.1), 0.5, 1e-4);
  EXPECT_NEAR(JoystickMap::deflection(32767, kXpad, false, 0.1), 1.0, kEps);
  // A trigger-like range [0, 255] is centred at 127.5.
  EXPECT_NEAR(JoystickMap::deflection(255, {0, 255}, false, 0.0), 1.0, kEps);
  EXPECT_NEAR(JoystickMap::deflection(0, {0, 255}, false, 0.0), -1.0, kEps);
  // Beyond the reported range is full deflection, not more.
  EXPECT_NEAR(JoystickMap::deflection(400, {0, 255}, false, 0.0), 1.0, kEps);
}

TEST(JoystickMap, NothingMovesUntilTheDeadManIsHeld) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 0.0);
  EXPECT_EQ(map.state(), State::kStopped);
  // Stick full up, full left: the sticks say so, the command is a stop.
  play(map, {abs(ABS_Y, -32768), abs(ABS_RX, -32768), syn()}, 0.1);
  EXPECT_EQ(map.state(), State::kStopped);
  EXPECT_EQ(map.command(), (JoyCommand{0.0, 0.0}));
  EXPECT_NEAR(map.sticks().speed, 2.0, kEps);
  EXPECT_NEAR(map.sticks().steer, 0.45, kEps);
  // Dead-man pressed: the frame is taken only at its SYN_REPORT.
  EXPECT_FALSE(map.feed(key(BTN_TL, 1), 0.2));
  EXPECT_EQ(map.state(), State::kStopped);
  EXPECT_TRUE(map.feed(syn(), 0.2));
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_NEAR(map.command().speed, 2.0, kEps);
  EXPECT_NEAR(map.command().steer, 0.45, kEps);
  // Half right, three quarters up.
  play(map, {abs(ABS_RX, 16384), abs(ABS_Y, -24576), syn()}, 0.3);
  const double up = (24576.0 - 0.5) / 32767.5, right = (16384.0 + 0.5) / 32767.5;
  EXPECT_NEAR(map.command().speed, 2.0 * (up - 0.1) / 0.9, 1e-9);
  EXPECT_NEAR(map.command().steer, -0.45 * (right - 0.1) / 0.9, 1e-9);
  // Auto-repeat (value 2) is still held; another button is not the dead-man.
  play(map, {key(BTN_TL, 2), key(BTN_TR, 0), syn()}, 0.4);
  EXPECT_EQ(map.state(), State::kDriving);
  // Released: a stop at once, whatever the sticks say.
  play(map, {key(BTN_TL, 0), syn()}, 0.5);
  EXPECT_EQ(map.state(), State::kStopped);
  EXPECT_EQ(map.command(), (JoyCommand{0.0, 0.0}));
}

TEST(JoystickMap, TheDeadZoneCentresSmallDeflections) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 0.0);
  play(map, {key(BTN_TL, 1), abs(ABS_Y, -3000), abs(ABS_RX, 3200), syn()}, 0.1);
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_EQ(map.command().speed, 0.0);
  EXPECT_EQ(map.command().steer, 0.0);
}

TEST(JoystickMap, ForwardOnlyAndTheInversionFollowsTheFile) {
  // Inverted (the shipped file): stick pulled down is the other half, speed 0.
  JoystickMap inv(mapping(), kXpad, kXpad);
  inv.start(0, 0, false, 0.0);
  play(inv, {key(BTN_TL, 1), abs(ABS_Y, 32767), syn()}, 0.1);
  EXPECT_EQ(inv.state(), State::kDriving);
  EXPECT_EQ(inv.command().speed, 0.0);
  // Not inverted: the maximum is full speed, the minimum is speed 0; steering's sign too.
  JoystickMapping m = mapping();
  m.speed.inverted = false;
  m.steer.inverted = false;
  JoystickMap plain(m, kXpad, kXpad);
  plain.start(0, 0, false, 0.0);
  play(plain, {key(BTN_TL, 1), abs(ABS_Y, 32767), abs(ABS_RX, 32767), syn()}, 0.1);
  EXPECT_NEAR(plain.command().speed, 2.0, kEps);
  EXPECT_NEAR(plain.command().steer, 0.45, kEps);
  play(plain, {abs(ABS_Y, -32768), syn()}, 0.2);
  EXPECT_EQ(plain.command().speed, 0.0);
  // A device range other than xpad's: read from absinfo, here [0, 1023].
  JoystickMap other(mapping(), {0, 1023}, {0, 1023});
  other.start(512, 512, false, 0.0);
  play(other, {key(BTN_TL, 1), abs(ABS_Y, 0), syn()}, 0.1);
  EXPECT_NEAR(other.command().speed, 2.0, kEps);
  EXPECT_NEAR(other.command().steer, 0.0, kEps);
}

TEST(JoystickMap, HeldAtStartDrivesOnlyAfterAReleaseAndAPress) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(-32768, 0, true, 0.0);  // a button stuck down, or held before the station started
  EXPECT_EQ(map.state(), State::kStopped);
  play(map, {abs(ABS_Y, -32000), syn()}, 0.1);
  EXPECT_EQ(map.state(), State::kStopped);
  play(map, {key(BTN_TL, 0), syn()}, 0.2);
  EXPECT_EQ(map.state(), State::kStopped);
  play(map, {key(BTN_TL, 1), syn()}, 0.3);
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_GT(map.command().speed, 1.9);
}

TEST(JoystickMap, SynDroppedForgetsTheOpenFrameAndStopsUntilTheNextReport) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 0.0);
  play(map, {key(BTN_TL, 1), abs(ABS_Y, -16384), syn()}, 0.1);
  ASSERT_EQ(map.state(), State::kDriving);
  const double before = map.command().speed;
  // Half a frame, then the kernel's buffer overflowed: the half frame is not taken.
  EXPECT_FALSE(map.feed(abs(ABS_Y, -32768), 0.2));
  EXPECT_TRUE(map.feed(dropped(), 0.2));
  EXPECT_EQ(map.state(), State::kWaiting);
  EXPECT_EQ(map.command(), (JoyCommand{0.0, 0.0}));
  EXPECT_NEAR(map.sticks().speed, before, kEps);
  // libevdev's re-read of the device's state (LIBEVDEV_READ_FLAG_SYNC), one frame: taken.
  play(map, {abs(ABS_Y, -8192)}, 0.25);
  EXPECT_EQ(map.state(), State::kWaiting);
  EXPECT_TRUE(map.feed(syn(), 0.25));
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_NEAR(map.command().speed, 2.0 * ((8192.0 - 0.5) / 32767.5 - 0.1) / 0.9, 1e-9);
  // The dead-man released while events were lost: the re-read frame says so, stop.
  play(map, {dropped(), key(BTN_TL, 0), syn()}, 0.3);
  EXPECT_EQ(map.state(), State::kStopped);
}

TEST(JoystickMap, NoEventForTheTimeoutWithTheDeadManHeldIsLost) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 10.0);
  play(map, {key(BTN_TL, 1), abs(ABS_Y, -32768), syn()}, 10.1);
  EXPECT_FALSE(map.tick(10.5));
  EXPECT_FALSE(map.tick(10.6));  // exactly the timeout: not yet
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_TRUE(map.tick(10.61));
  EXPECT_EQ(map.state(), State::kLost);
  EXPECT_EQ(map.lost_by(), Lost::kTimeout);
  EXPECT_EQ(map.command(), (JoyCommand{0.0, 0.0}));
  EXPECT_FALSE(map.tick(11.0));  // said once
  // Events again with the dead-man held: still lost, never straight back to driving.
  play(map, {abs(ABS_Y, -30000), syn(), key(BTN_TL, 2), syn()}, 11.1);
  EXPECT_EQ(map.state(), State::kLost);
  // Released: taken again, stopped; pressed: drives.
  play(map, {key(BTN_TL, 0), syn()}, 11.2);
  EXPECT_EQ(map.state(), State::kStopped);
  EXPECT_EQ(map.lost_by(), Lost::kNone);
  play(map, {key(BTN_TL, 1), syn()}, 11.3);
  EXPECT_EQ(map.state(), State::kDriving);
}

TEST(JoystickMap, EveryEventResetsTheTimeoutAndItRunsOnlyWhileDriving) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 0.0);
  EXPECT_FALSE(map.tick(100.0));  // released: a silent pad is not a lost one
  EXPECT_EQ(map.state(), State::kStopped);
  play(map, {key(BTN_TL, 1), syn()}, 100.0);
  for (double t = 100.4; t < 103.0; t += 0.4) {
    (void)map.feed(ev(EV_MSC, MSC_SCAN, 0x90001), t);  // any event counts
    EXPECT_FALSE(map.tick(t + 0.45));
  }
  EXPECT_EQ(map.state(), State::kDriving);
  // timeout_s 0: off.
  JoystickMapping m = mapping();
  m.timeout_s = 0.0;
  JoystickMap off(m, kXpad, kXpad);
  off.start(0, 0, false, 0.0);
  play(off, {key(BTN_TL, 1), syn()}, 0.0);
  EXPECT_FALSE(off.tick(1e6));
  EXPECT_EQ(off.state(), State::kDriving);
}

TEST(JoystickMap, ALostDeviceStaysLost) {
  JoystickMap map(mapping(), kXpad, kXpad);
  map.start(0, 0, false, 0.0);
  play(map, {key(BTN_TL, 1), abs(ABS_Y, -32768), syn()}, 0.1);
  map.lose();
  EXPECT_EQ(map.state(), State::kLost);
  EXPECT_EQ(map.lost_by(), Lost::kDevice);
  EXPECT_EQ(map.command(), (JoyCommand{0.0, 0.0}));
  play(map, {key(BTN_TL, 0), syn(), key(BTN_TL, 1), syn()}, 0.2);
  EXPECT_EQ(map.state(), State::kLost);
}

TEST(JoystickMap, AllocatesNothing) {
  if (!convoy::testing::AllocCounter::available()) GTEST_SKIP() << "sanitizer build replaces malloc";
  JoystickMap map(mapping(), kXpad, kXpad);
  const std::vector<input_event> frames = {key(BTN_TL, 1), abs(ABS_Y, -20000), abs(ABS_RX, 9000), syn(),
                                           dropped(),      abs(ABS_Y, -100),   syn(),            key(BTN_TL, 0),
                                           syn()};
  convoy::testing::AllocCounter counter;
  counter.start();
  map.start(0, 0, false, 0.0);
  double t = 0.0;
  for (int i = 0; i < 100; ++i) {
    for (const auto& e : frames) (void)map.feed(e, t += 0.01);
    (void)map.tick(t);
    (void)map.command();
  }
  map.lose();
  EXPECT_EQ(counter.stop(), 0);
}

// ---- When the station sends ----

using convoy::station::SendPolicy;

// The station's loop: every 50 ms. Returns the send times in [from, to).
std::vector<double> sends(SendPolicy& p, double from, double to) {
  std::vector<double> out;
  for (int i = static_cast<int>(from * 20.0 + 0.5); i < static_cast<int>(to * 20.0 + 0.5); ++i) {
    const double t = i * 0.05;
    if (p.due(t)) out.push_back(t);
  }
  return out;
}

TEST(StationSendPolicy, ResendsTwiceASecondAndAStopAtOnceWithinTheTrucksRateLimit) {
  SendPolicy p;
  EXPECT_EQ(sends(p, 0.0, 2.0).size(), 4u);  // 0, 0.5, 1.0, 1.5
  // A stop right after a re-send waits for the 0.2 s gap, then goes at once.
  ASSERT_TRUE(p.due(2.0));
  p.stop_now();
  EXPECT_FALSE(p.due(2.1));
  EXPECT_TRUE(p.due(2.21));
  EXPECT_FALSE(p.due(2.5));  // the re-send counts from the stop
  EXPECT_TRUE(p.due(2.75));
  // An operator pumping the dead-man 20 times a second: never more than 5 a second,
  // half of truck 1's 10 (a refused stop would leave it on its last command).
  std::vector<double> t;
  for (int i = 60; i < 160; ++i) {
    p.stop_now();
    if (p.due(i * 0.05)) t.push_back(i * 0.05);
  }
  EXPECT_GE(t.size(), 20u);  // every 0.2 s, or the 50 ms tick after it
  EXPECT_LE(t.size(), 25u);
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_GE(t[k] - t[k - 1], 0.2 - 1e-9);
}

TEST(StationSendPolicy, ALostJoystickSendsOneStopAtOnceThenNothing) {
  SendPolicy p;
  (void)sends(p, 0.0, 1.0);
  p.lost();
  EXPECT_FALSE(p.silent());
  const auto after = sends(p, 1.0, 10.0);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_NEAR(after[0], 1.0, 1e-9);
  EXPECT_TRUE(p.silent());
  // Taken again (the dead-man released after a timeout): re-sends as before.
  p.back();
  EXPECT_FALSE(p.silent());
  EXPECT_EQ(sends(p, 10.0, 12.0).size(), 4u);
  // Lost again: one stop again.
  p.lost();
  EXPECT_EQ(sends(p, 12.0, 20.0).size(), 1u);
}

// ---- The file ----

const std::string kShipped = std::string(CONVOY_CONFIG_DIR) + "/joystick.yaml";

std::string shipped_text() {
  std::ifstream in(kShipped);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The shipped text with one line replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string s = shipped_text();
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::string error_of(const std::string& text) {
  try {
    (void)convoy::station::parse_joystick_config(text, "joy.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(JoystickConfig, TheShippedFileIsAnXpadPad) {
  const JoystickMapping m = convoy::station::load_joystick_config(kShipped);
  EXPECT_EQ(m.speed.code, ABS_Y);
  EXPECT_TRUE(m.speed.inverted);
  EXPECT_DOUBLE_EQ(m.speed.full, 2.0);
  EXPECT_EQ(m.steer.code, ABS_RX);
  EXPECT_TRUE(m.steer.inverted);
  EXPECT_DOUBLE_EQ(m.steer.full, 0.45);
  EXPECT_EQ(m.deadman, BTN_TL);
  EXPECT_DOUBLE_EQ(m.dead_zone, 0.1);
  EXPECT_DOUBLE_EQ(m.timeout_s, 0.5);
}

TEST(JoystickConfig, ErrorsNameTheFileTheLineAndTheKey) {
  EXPECT_EQ(error_of(with("full_speed: 2.0", "full_speed: 20")).rfind("joy.yaml:15: key 'speed.full_speed' = 20 is out of range; allowed [0.01, 12] m/s", 0), 0u)
      << error_of(with("full_speed: 2.0", "full_speed: 20"));
  EXPECT_EQ(error_of(with("axis: ABS_RX", "axis: ABS_WHEELY")),
            "joy.yaml:18: key 'steer.axis' = 'ABS_WHEELY' is not an evdev absolute axis (ABS_X, ABS_Y, ABS_RX, ABS_RY, ...)");
  EXPECT_EQ(error_of(with("axis: ABS_RX", "axis: ABS_Y")), "joy.yaml:18: key 'steer.axis' = 'ABS_Y' is the speed axis too (speed.axis)");
  EXPECT_EQ(error_of(with("deadman: BTN_TL", "deadman: ABS_Z")),
            "joy.yaml:22: key 'deadman' = 'ABS_Z' is not an evdev button (BTN_TL, BTN_TR, BTN_SOUTH, ...)");
  EXPECT_EQ(error_of(with("timeout_s: 0.5", "timeout_s: 0.01")),
            "joy.yaml:24: key 'timeout_s' = 0.01 is out of range; allowed 0 (off) or [0.05, 5] s");
  EXPECT_EQ(error_of(with("inverted: true       # true: the axis' minimum is full speed", "inverted: maybe #")),
            "joy.yaml:14: key 'speed.inverted' must be true or false");
  EXPECT_EQ(error_of(with("dead_zone: 0.1", "dead_zone: 0.1\nwobble: 3")).rfind("joy.yaml:24: unknown key 'wobble'", 0), 0u);
  EXPECT_EQ(error_of(with("  full_steer: 0.45", "  full_steering: 0.45")).rfind("joy.yaml:20: unknown key 'steer.full_steering'", 0), 0u);
  EXPECT_EQ(error_of(with("dead_zone: 0.1 ", "")).rfind("joy.yaml:", 0), 0u);
  EXPECT_NE(error_of(with("dead_zone: 0.1 ", "")).find("missing key 'dead_zone'"), std::string::npos);
  EXPECT_EQ(error_of(with("deadman: BTN_TL", "deadman: BTN_TL\ndeadman: BTN_TR")),
            "joy.yaml:23: key 'deadman' given twice (first at line 22)");
  try {
    (void)convoy::station::load_joystick_config("/nonexistent/joy.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/joy.yaml: cannot open joystick config (No such file or directory)");
  }
}

// ---- The reader loop over raw input_event records ----

// Raw struct input_event records from a file descriptor, as read(2) returns them from
// /dev/input/eventN (here: a pipe). End of stream is a lost device.
class RawEvents final : public EventSource {
 public:
  explicit RawEvents(int fd) : fd_(fd) {}
  Read next(input_event& ev, std::string& why) override {
    const ssize_t n = ::read(fd_, &ev, sizeof ev);
    if (n == static_cast<ssize_t>(sizeof ev)) return Read::kEvent;
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return Read::kNone;
    why = n == 0 ? "end of stream" : n < 0 ? std::strerror(errno) : "a cut record";
    return Read::kGone;
  }
  [[nodiscard]] int fd() const override { return fd_; }

 private:
  int fd_;
};

struct Pipe {
  int r = -1, w = -1;
  Pipe() {
    int p[2];
    EXPECT_EQ(::pipe2(p, O_NONBLOCK | O_CLOEXEC), 0);
    r = p[0];
    w = p[1];
  }
  ~Pipe() {
    if (r >= 0) ::close(r);
    if (w >= 0) ::close(w);
  }
  void write(const std::vector<input_event>& evs) const {
    ASSERT_EQ(::write(w, evs.data(), evs.size() * sizeof(input_event)),
              static_cast<ssize_t>(evs.size() * sizeof(input_event)));
  }
  void close_writer() {
    ::close(w);
    w = -1;
  }
};

// Pumps until `done` or `limit_s`; returns the last result that changed something.
template <class Done>
convoy::station::PumpResult pump_until(EventSource& src, JoystickMap& map, double limit_s, Done done) {
  convoy::station::PumpResult last;
  const double end = convoy::station::mono_s() + limit_s;
  while (convoy::station::mono_s() < end && !done()) {
    auto r = convoy::station::pump(src, map, 20);
    if (r.changed) last = r;
  }
  return last;
}

TEST(JoystickPump, ReadsRecordedFramesTimesOutAndLosesTheStreamAtItsEnd) {
  Pipe p;
  RawEvents src(p.r);
  JoystickMapping m = mapping();
  m.timeout_s = 0.3;  // events come every 0.1 s below: 0.2 s of margin for a loaded machine
  JoystickMap map(m, kXpad, kXpad);
  map.start(0, 0, false, convoy::station::mono_s());
  // Dead-man, full up, a quarter left, in two writes: the frame is taken whole.
  p.write({key(BTN_TL, 1), abs(ABS_Y, -32768)});
  (void)convoy::station::pump(src, map, 50);
  EXPECT_EQ(map.state(), State::kStopped);
  p.write({abs(ABS_RX, -8192), syn()});
  (void)pump_until(src, map, 1.0, [&] { return map.state() == State::kDriving; });
  ASSERT_EQ(map.state(), State::kDriving);
  EXPECT_NEAR(map.command().speed, 2.0, kEps);
  EXPECT_NEAR(map.command().steer, 0.45 * ((8192.0 - 0.5) / 32767.5 - 0.1) / 0.9, 1e-9);
  // Events keep it alive past the timeout.
  for (int i = 0; i < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    p.write({abs(ABS_RX, -8192 - i), syn()});
    (void)convoy::station::pump(src, map, 0);
    EXPECT_EQ(map.state(), State::kDriving) << i;
  }
  // Then nothing: lost by the timeout, within a pump's wait of it.
  const double quiet = convoy::station::mono_s();
  auto r = pump_until(src, map, 2.0, [&] { return map.state() == State::kLost; });
  const double took = convoy::station::mono_s() - quiet;
  EXPECT_TRUE(r.lost_now);
  EXPECT_EQ(map.lost_by(), Lost::kTimeout);
  EXPECT_GE(took, 0.2);
  EXPECT_LT(took, 1.0);
  // Released and pressed again: drives.
  p.write({key(BTN_TL, 0), syn(), key(BTN_TL, 1), syn()});
  (void)pump_until(src, map, 1.0, [&] { return map.state() == State::kDriving; });
  EXPECT_EQ(map.state(), State::kDriving);
  // The writer goes (as an unplugged device's read fails): lost, for good.
  p.close_writer();
  r = pump_until(src, map, 1.0, [&] { return map.state() == State::kLost; });
  EXPECT_TRUE(r.lost_now);
  EXPECT_EQ(r.why, "end of stream");
  EXPECT_EQ(map.lost_by(), Lost::kDevice);
  EXPECT_FALSE(convoy::station::pump(src, map, 0).changed);
}

// ---- The device ----

std::string open_error(const std::string& path) {
  try {
    (void)EvdevJoystick::open(path, mapping());
  } catch (const JoystickError& e) {
    return e.what();
  }
  return "";
}

TEST(JoystickDevice, AMissingPathOrAFileThatIsNoInputDeviceIsNamed) {
  EXPECT_EQ(open_error("/dev/does-not-exist"), "/dev/does-not-exist: cannot open (No such file or directory)");
  EXPECT_EQ(open_error("/dev/null").rfind("/dev/null: not an evdev input device (", 0), 0u) << open_error("/dev/null");
}

TEST(JoystickDevice, AutoSaysWhatItLookedAt) {
  const auto dir = std::filesystem::temp_directory_path() / ("convoy-joy-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto auto_error = [&] {
    try {
      (void)EvdevJoystick::open_auto(mapping(), dir.string());
    } catch (const JoystickError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(auto_error(), "--joystick auto: no " + dir.string() + "/event* has ABS_Y, ABS_RX and BTN_TL (there are none)");
  // Not input devices, tried in number order; other names are not looked at.
  for (const char* f : {"event10", "event2", "mouse0", "eventx"}) std::ofstream(dir / f) << "x";
  EXPECT_EQ(auto_error(), "--joystick auto: no " + dir.string() + "/event* has ABS_Y, ABS_RX and BTN_TL:\n  " +
                              (dir / "event2").string() + ": not an evdev input device (Inappropriate ioctl for device)\n  " +
                              (dir / "event10").string() + ": not an evdev input device (Inappropriate ioctl for device)");
  std::filesystem::remove_all(dir);
  EXPECT_EQ(auto_error().rfind("--joystick auto: cannot list " + dir.string() + " (", 0), 0u);
}

// A real evdev device through the kernel's uinput: only where /dev/uinput exists (and
// may be opened), skipped and shown skipped otherwise.
class Uinput {
 public:
  Uinput() {
    dev_ = libevdev_new();
    libevdev_set_name(dev_, "convoy test pad");
    input_absinfo info{0, -32768, 32767, 16, 128, 0};
    libevdev_enable_event_type(dev_, EV_ABS);
    for (unsigned c : {ABS_X, ABS_Y, ABS_RX, ABS_RY}) libevdev_enable_event_code(dev_, EV_ABS, c, &info);
    libevdev_enable_event_type(dev_, EV_KEY);
    for (unsigned c : {BTN_SOUTH, BTN_TL, BTN_TR}) libevdev_enable_event_code(dev_, EV_KEY, c, nullptr);
    rc_ = libevdev_uinput_create_from_device(dev_, LIBEVDEV_UINPUT_OPEN_MANAGED, &ui_);
  }
  ~Uinput() {
    destroy();
    libevdev_free(dev_);
  }
  [[nodiscard]] int rc() const { return rc_; }
  [[nodiscard]] std::string node() const { return libevdev_uinput_get_devnode(ui_); }
  void send(const std::vector<input_event>& evs) {
    for (const auto& e : evs) ASSERT_EQ(libevdev_uinput_write_event(ui_, e.type, e.code, e.value), 0);
  }
  void destroy() {
    if (ui_) libevdev_uinput_destroy(ui_);
    ui_ = nullptr;
  }

 private:
  libevdev* dev_ = nullptr;
  libevdev_uinput* ui_ = nullptr;
  int rc_ = -1;
};

TEST(JoystickUinput, ARealDeviceDrivesStopsAndIsLostWhenUnplugged) {
  if (::access("/dev/uinput", W_OK) != 0) GTEST_SKIP() << "no writable /dev/uinput (" << std::strerror(errno) << ")";
  Uinput pad;
  if (pad.rc() < 0) GTEST_SKIP() << "uinput refused a device (" << std::strerror(-pad.rc()) << ")";
  // udev may take a moment to make the node readable.
  std::unique_ptr<EvdevJoystick> j;
  for (int i = 0; i < 50 && !j; ++i) {
    try {
      j = EvdevJoystick::open(pad.node(), mapping());
    } catch (const JoystickError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ASSERT_TRUE(j) << open_error(pad.node());
  EXPECT_EQ(j->name(), "convoy test pad");
  EXPECT_EQ(j->speed_range().min, -32768);
  EXPECT_EQ(j->speed_range().max, 32767);
  JoystickMap map(mapping(), j->speed_range(), j->steer_range());
  map.start(j->speed_value(), j->steer_value(), j->deadman_held(), convoy::station::mono_s());
  EXPECT_EQ(map.state(), State::kStopped);
  pad.send({key(BTN_TL, 1), abs(ABS_Y, -32768), abs(ABS_RX, 32767), syn()});
  (void)pump_until(*j, map, 1.0, [&] { return map.state() == State::kDriving; });
  ASSERT_EQ(map.state(), State::kDriving);
  EXPECT_NEAR(map.command().speed, 2.0, kEps);
  EXPECT_NEAR(map.command().steer, -0.45, kEps);
  pad.send({key(BTN_TL, 0), syn()});
  (void)pump_until(*j, map, 1.0, [&] { return map.state() == State::kStopped; });
  EXPECT_EQ(map.state(), State::kStopped);
  pad.send({key(BTN_TL, 1), syn()});
  (void)pump_until(*j, map, 1.0, [&] { return map.state() == State::kDriving; });
  // A flood unread overflows the kernel's buffer (SYN_DROPPED): whatever was dropped,
  // the state read after it is the device's last one.
  for (int i = 0; i < 4000; ++i) pad.send({abs(ABS_Y, -(i % 30000)), abs(ABS_RX, i % 20000), syn()});
  pad.send({abs(ABS_Y, -32768), abs(ABS_RX, -32768), syn()});
  (void)pump_until(*j, map, 1.0, [&] { return map.state() == State::kDriving && map.command().steer > 0.44; });
  EXPECT_EQ(map.state(), State::kDriving);
  EXPECT_NEAR(map.command().speed, 2.0, kEps);
  EXPECT_NEAR(map.command().steer, 0.45, kEps);
  pad.destroy();  // unplugged
  const auto r = pump_until(*j, map, 2.0, [&] { return map.state() == State::kLost; });
  EXPECT_TRUE(r.lost_now);
  EXPECT_EQ(map.lost_by(), Lost::kDevice);
  EXPECT_NE(r.why.find("No such device"), std::string::npos) << r.why;
}

}  // namespace
