#include "convoy/station/joystick_device.hpp"

#include <fcntl.h>
#include <libevdev/libevdev.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>
#include <vector>

#include "convoy/station/joystick_config.hpp"

namespace convoy::station {

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

std::unique_ptr<EvdevJoystick> EvdevJoystick::open(const std::string& path, const JoystickMapping& m) {
  std::unique_ptr<EvdevJoystick> j(new EvdevJoystick());
  j->path_ = path;
  j->fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (j->fd_ < 0) throw JoystickError(path + ": cannot open (" + std::strerror(errno) + ")");
  if (const int rc = libevdev_new_from_fd(j->fd_, &j->dev_); rc < 0) {
    j->dev_ = nullptr;
    throw JoystickError(path + ": not an evdev input device (" + std::strerror(-rc) + ")");
  }
  const char* name = libevdev_get_name(j->dev_);
  j->name_ = name ? name : "";
  const std::string who = path + " (" + j->name_ + ")";
  auto axis = [&](const AxisMapping& a, const char* key, AxisRange& range, std::int32_t& value) {
    const input_absinfo* info = libevdev_has_event_code(j->dev_, EV_ABS, a.code)
                                    ? libevdev_get_abs_info(j->dev_, a.code)
                                    : nullptr;
    if (!info) throw JoystickError(who + ": has no " + abs_name(a.code) + " (" + key + ")");
    if (info->minimum >= info->maximum) {
      throw JoystickError(who + ": " + abs_name(a.code) + " (" + key + ") reports the range [" +
                          std::to_string(info->minimum) + ", " + std::to_string(info->maximum) + "]");
    }
    range = {info->minimum, info->maximum};
    value = info->value;
  };
  axis(m.speed, "speed.axis", j->speed_range_, j->speed_value_);
  axis(m.steer, "steer.axis", j->steer_range_, j->steer_value_);
  if (!libevdev_has_event_code(j->dev_, EV_KEY, m.deadman)) {
    throw JoystickError(who + ": has no " + key_name(m.deadman) + " (deadman)");
  }
  j->deadman_held_ = libevdev_get_event_value(j->dev_, EV_KEY, m.deadman) != 0;
  j->speed_code_ = m.speed.code;
  j->steer_code_ = m.steer.code;
  j->deadman_code_ = m.deadman;
  return j;
}

std::unique_ptr<EvdevJoystick> EvdevJoystick::open_auto(const JoystickMapping& m, const std::string& dir) {
  std::error_code ec;
  std::vector<std::pair<long, std::string>> found;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    if (f.rfind("event", 0) != 0 || f.size() == 5) continue;
    char* tail = nullptr;
    const long n = std::strtol(f.c_str() + 5, &tail, 10);
    if (*tail == '\0') found.emplace_back(n, it->path().string());
  }
  const std::string wanted = abs_name(m.speed.code) + ", " + abs_name(m.steer.code) + " and " + key_name(m.deadman);
  if (ec) throw JoystickError("--joystick auto: cannot list " + dir + " (" + ec.message() + ")");
  std::sort(found.begin(), found.end());
  std::string tried;
  for (const auto& [n, path] : found) {
    try {
      return open(path, m);
    } catch (const JoystickError& e) {
      tried += std::string("\n  ") + e.what();
    }
  }
  throw JoystickError("--joystick auto: no " + dir + "/event* has " + wanted +
                      (found.empty() ? std::string(" (there are none)") : ":" + tried));
}

EvdevJoystick::~EvdevJoystick() {
  if (dev_) libevdev_free(dev_);
  if (fd_ >= 0) ::close(fd_);
}

EventSource::Read EvdevJoystick::next(input_event& ev, std::string& why) {
  if (state_next_ < state_size_) {
    ev = state_frame_[state_next_++];
    return Read::kEvent;
  }
  for (;;) {
    const int rc = libevdev_next_event(dev_, syncing_ ? LIBEVDEV_READ_FLAG_SYNC : LIBEVDEV_READ_FLAG_NORMAL, &ev);
    if (rc == LIBEVDEV_READ_STATUS_SUCCESS) return Read::kEvent;
    if (rc == LIBEVDEV_READ_STATUS_SYNC) {
      syncing_ = true;  // the first is the SYN_DROPPED itself, then the device's state
      return Read::kEvent;
    }
    if (rc == -EAGAIN) {
      if (!syncing_) return Read::kNone;
      syncing_ = false;  // the state is read: close it with one whole frame, then the stream
      auto at = [](std::uint16_t type, std::uint16_t code, int value) {
        input_event e{};
        e.type = type;
        e.code = code;
        e.value = value;
        return e;
      };
      state_frame_ = {at(EV_ABS, speed_code_, libevdev_get_event_value(dev_, EV_ABS, speed_code_)),
                      at(EV_ABS, steer_code_, libevdev_get_event_value(dev_, EV_ABS, steer_code_)),
                      at(EV_KEY, deadman_code_, libevdev_get_event_value(dev_, EV_KEY, deadman_code_)),
                      at(EV_SYN, SYN_REPORT, 0)};
      state_size_ = state_frame_.size();
      state_next_ = 1;
      ev = state_frame_[0];
      return Read::kEvent;
    }
    if (rc == -EINTR) continue;
    why = path_ + ": " + std::strerror(-rc);
    return Read::kGone;
  }
}

PumpResult pump(EventSource& src, JoystickMap& map, int wait_ms) {
  PumpResult r;
  if (map.state() == JoystickMap::State::kLost && map.lost_by() == JoystickMap::Lost::kDevice) return r;
  pollfd p{src.fd(), POLLIN, 0};
  const int n = ::poll(&p, 1, wait_ms);
  if (n > 0) {
    // Whatever poll says (POLLHUP, POLLERR on an unplugged device), reading tells.
    input_event ev{};
    std::string why;
    for (;;) {
      const EventSource::Read got = src.next(ev, why);
      if (got == EventSource::Read::kNone) break;
      if (got == EventSource::Read::kGone) {
        map.lose();
        r.changed = r.lost_now = true;
        r.why = why;
        return r;
      }
      r.changed = map.feed(ev, mono_s()) || r.changed;
    }
  } else if (n < 0 && errno != EINTR) {
    map.lose();
    r.changed = r.lost_now = true;
    r.why = std::string("poll: ") + std::strerror(errno);
    return r;
  }
  if (map.tick(mono_s())) {
    r.changed = r.lost_now = true;
    r.why = "no event for longer than the timeout with the dead-man held";
  }
  return r;
}

}  // namespace convoy::station
