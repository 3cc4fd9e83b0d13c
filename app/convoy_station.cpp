// convoy-station: the base station. Sends truck 1 the leader command (a target speed,
// a new mission as waypoints, or joystick-style speed and steering) and shows the
// convoy's live states and modes.
//
//   convoy-station [--convoy-id N] [--domain D] [--dds-config FILE] [--speed V]
//                  [--duration S] [--json] [--joystick /dev/input/eventN|auto
//                  [--joystick-config FILE]]
//
// Commands on stdin, one per line:
//   speed V              target speed for the convoy [m/s]
//   joy V STEER          drive truck 1 directly: speed [m/s], steering [rad]
//   waypoints X,Y X,Y..  a new mission path through these points (mission frame, m)
//   stop                 target speed 0
//   quit
// The command is re-sent twice a second: truck 1 stops when it has not heard the
// station for a second, once it has heard it at all.
//
// With --joystick, a gamepad drives truck 1 instead (joystick commands, kind 1) through
// the mapping in --joystick-config (config/joystick.yaml): speed 0 unless the dead-man
// button is held. Losing the joystick (unplugged, a read error, or no event for the
// file's timeout_s with the dead-man held) sends one stop at once and then nothing, so
// truck 1's station-silence timeout holds it stopped, as when the station is lost.
// stdin then takes `quit` only.
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "convoy/control/path_spec.hpp"
#include "convoy/stack/path_problem.hpp"

#include "convoy/runtime/cli_checks.hpp"
#include <nlohmann/json.hpp>

#include "convoy/comms/dds_link.hpp"
#include "convoy/config/config_error.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "convoy/station/joystick_config.hpp"
#include "convoy/station/joystick_device.hpp"
#include "convoy/station/send_policy.hpp"

namespace {

using namespace convoy;

using runtime::realtime_ns;

// Nothing but blanks left: "speed 5 junk" is a typo, not a speed.
bool nothing_left(std::istringstream& in) {
  in >> std::ws;
  return in.eof();
}

// Parses one stdin line into the command; returns an error text or "".
std::string apply(const std::string& line, comms::LeaderCmd& cmd, bool& quit) {
  std::istringstream in(line);
  std::string word;
  if (!(in >> word)) return "";
  if (word == "quit" || word == "exit") {
    quit = true;
    return "";
  }
  if (word == "stop") {
    cmd.kind = 0;
    cmd.target_speed = 0.0;
    cmd.steer = 0.0;
    cmd.waypoints.clear();
    return "";
  }
  if (word == "speed") {
    double v = 0;
    if (!(in >> v) || !std::isfinite(v) || v < 0.0 || v > 12.0 || !nothing_left(in)) {
      return "speed: expected one number in [0, 12] m/s";
    }
    cmd.kind = 0;
    cmd.target_speed = v;
    cmd.steer = 0.0;
    cmd.waypoints.clear();
    return "";
  }
  if (word == "joy") {
    double v = 0, steer = 0;
    if (!(in >> v >> steer) || !nothing_left(in) || !std::isfinite(v) || !std::isfinite(steer) || v < 0.0 || v > 12.0 ||
        std::abs(steer) > 0.8) {
      return "joy: expected speed in [0, 12] m/s and steering in [-0.8, 0.8] rad";
    }
    cmd.kind = 1;
    cmd.target_speed = v;
    cmd.steer = steer;
    cmd.waypoints.clear();
    return "";
  }
  if (word == "waypoints") {
    std::vector<std::pair<double, double>> w;
    std::string xy;
    while (in >> xy) {
      double x = 0, y = 0;
      char comma = 0, tail = 0;
      if (std::sscanf(xy.c_str(), "%lf%c%lf%c", &x, &comma, &y, &tail) != 3 || comma != ',' || !std::isfinite(x) ||
          !std::isfinite(y)) {
        return "waypoints: '" + xy + "' is not X,Y";
      }
      w.emplace_back(x, y);
    }
    if (w.size() < 2 || w.size() > control::kMaxWaypoints) {
      return "waypoints: expected 2 to " + std::to_string(control::kMaxWaypoints) + " points";
    }
    // The truck builds the same spline and would refuse it: say why here instead.
    control::PathSpec spec;
    spec.kind = control::PathSpec::Kind::kWaypoints;
    for (const auto& [x, y] : w) {
      if (std::abs(x) >= 1e5 || std::abs(y) >= 1e5) return "waypoints: '" + std::to_string(x) + "," + std::to_string(y) + "' is beyond 1e5 m";
      (void)spec.waypoints.push({x, y});
    }
    if (const std::string problem = stack::path_problem(control::check_path(spec)); !problem.empty()) {
      return "waypoints: the path " + problem;
    }
    cmd.kind = 0;
    cmd.steer = 0.0;
    cmd.waypoints = w;
    return "";
  }
  return "unknown command '" + word + "' (speed V | joy V STEER | waypoints X,Y ... | stop | quit)";
}

// The station's state, shared by the input thread and the main loop under one mutex
// (the station is not real-time).
class Station {
 public:
  Station(comms::DdsLink& link, std::uint32_t convoy_id, double speed, bool joystick)
      : link_(link), convoy_id_(convoy_id), joystick_(joystick) {
    cmd_.convoy_id = convoy_id;
    cmd_.kind = joystick ? 1 : 0;  // the joystick starts stopped (JoystickMap::start)
    cmd_.target_speed = joystick ? 0.0 : speed;
  }

  // The joystick's reader: every event goes through the map; the command it gives is the
  // station's. A stop (the dead-man let go, the joystick lost) is sent at once.
  void read_joystick(station::EventSource& src, station::JoystickMap& map, double timeout_s) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      joy_state_ = map.state();
    }
    while (!quit_) {
      const station::PumpResult r = station::pump(src, map, 50);
      if (!r.changed) continue;
      std::lock_guard<std::mutex> lock(mu_);
      const station::JoyCommand c = map.command();
      const auto state = map.state();
      const bool was_moving = cmd_.target_speed > 0.0;
      if (cmd_.target_speed != c.speed || cmd_.steer != c.steer) ++seq_;
      cmd_.kind = 1;
      cmd_.target_speed = c.speed;
      cmd_.steer = c.steer;
      cmd_.waypoints.clear();
      if ((was_moving && c.speed == 0.0) || (state != joy_state_ && state != station::JoystickMap::State::kDriving)) {
        policy_.stop_now();
      }
      if (r.lost_now) {
        policy_.lost();
        if (map.lost_by() == station::JoystickMap::Lost::kTimeout) {
          std::fprintf(stderr,
                       "convoy-station: joystick lost (no event for %.2f s with the dead-man held): sending one stop, then "
                       "silence; truck 1 stops on its station timeout. Release and press the dead-man to drive again\n",
                       timeout_s);
        } else {
          std::fprintf(stderr,
                       "convoy-station: joystick lost (%s): sending one stop, then silence; truck 1 stops on its station "
                       "timeout\n",
                       r.why.c_str());
        }
      } else if (joy_state_ == station::JoystickMap::State::kLost && state != station::JoystickMap::State::kLost) {
        policy_.back();
        std::fprintf(stderr, "convoy-station: joystick back (dead-man released): sending again\n");
      }
      joy_state_ = state;
    }
  }

  // stdin is read with read(2) into our own buffer: every complete line is handled,
  // however many arrive at once and however long (512 waypoints).
  void read_input() {
    std::string pending;
    char chunk[4096];
    while (!quit_) {
      pollfd p{0, POLLIN, 0};
      if (poll(&p, 1, 200) <= 0) continue;
      const ssize_t n = read(0, chunk, sizeof chunk);
      if (n <= 0) break;  // end of input
      pending.append(chunk, static_cast<std::size_t>(n));
      for (std::size_t nl = pending.find('\n'); nl != std::string::npos && !quit_; nl = pending.find('\n')) {
        const std::string line = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        handle(line);
      }
    }
    input_closed_ = true;
  }

  // Until --duration, quit, or (without a duration) the end of input.
  // With a joystick, the end of input does not end it (the joystick drives).
  void run(double duration, bool json) {
    const auto t0 = std::chrono::steady_clock::now();
    double next_show = 0.0;
    while (!quit_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (duration > 0.0 && t >= duration) break;
      if (duration <= 0.0 && input_closed_ && !joystick_) break;
      take_states();
      send(t);  // when station::SendPolicy says so
      if (!json && t >= next_show) {
        next_show = t + 1.0;
        show(t);
      }
    }
    quit_ = true;
  }

  void print_json() const {
    nlohmann::json trucks = nlohmann::json::array();
    for (const auto& [truck, s] : last_) {
      trucks.push_back({{"truck", truck},
                        {"mode", stack::to_string(static_cast<stack::RunMode>(s.mode))},
                        {"speed", s.speed},
                        {"target_speed", s.target_speed},
                        {"px", s.px},
                        {"py", s.py},
                        {"mission", s.mission_seq},
                        {"age_ms", static_cast<double>(realtime_ns() - last_seen_.at(truck)) * 1e-6}});
    }
    nlohmann::json out{{"trucks", trucks}, {"bad_lines", bad_lines_}, {"commands_sent", seq_}};
    if (joystick_) out["joystick"] = station::to_string(joy_state_);
    std::printf("%s\n", out.dump().c_str());
  }

 private:
  void handle(const std::string& line) {
    std::lock_guard<std::mutex> lock(mu_);
    bool q = false;
    comms::LeaderCmd next = cmd_;
    const std::string err = apply(line, next, q);
    if (!err.empty()) {
      ++bad_lines_;
      std::fprintf(stderr, "convoy-station: %s\n", err.c_str());
      return;
    }
    if (q) {
      quit_ = true;
      return;
    }
    if (joystick_) {
      ++bad_lines_;
      std::fprintf(stderr, "convoy-station: '%s' ignored: the joystick drives truck 1 (--joystick); stdin takes quit only\n",
                   line.c_str());
      return;
    }
    cmd_ = next;
    ++seq_;  // a changed command; a mission is rebuilt once per sequence number
  }

  void take_states() {
    for (int n = link_.take_states(buf_.data(), static_cast<int>(buf_.size())); n > 0;
         n = link_.take_states(buf_.data(), static_cast<int>(buf_.size()))) {
      for (int k = 0; k < n; ++k) {
        const auto& s = buf_[static_cast<std::size_t>(k)];
        if (s.convoy_id != convoy_id_) continue;
        last_[s.truck] = s;
        last_seen_[s.truck] = realtime_ns();
      }
    }
  }

  void send(double t) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!policy_.due(t)) return;
    cmd_.seq = seq_;
    cmd_.sample_time_ns = realtime_ns();
    (void)link_.publish(cmd_);
  }

  void show(double t) {
    std::lock_guard<std::mutex> lock(mu_);
    std::printf("t=%6.1f s  command: %s %.2f m/s%s%s\n", t, cmd_.kind == 1 ? "joystick" : "target", cmd_.target_speed,
                cmd_.waypoints.empty() ? "" : (" on " + std::to_string(cmd_.waypoints.size()) + " waypoints").c_str(),
                joystick_ ? (" steer " + std::to_string(cmd_.steer) + " rad, joystick " +
                             station::to_string(joy_state_) +
                             (joy_state_ == station::JoystickMap::State::kLost ? " (silent)" : ""))
                                .c_str()
                          : "");
    for (const auto& [truck, s] : last_) {
      std::printf("  truck %2d  %-15s v %5.2f m/s  v_t %5.2f  (%8.2f, %8.2f)  s %8.1f m  age %5.0f ms%s%s\n", truck,
                  stack::to_string(static_cast<stack::RunMode>(s.mode)), s.speed, s.target_speed, s.px, s.py, s.path_s,
                  static_cast<double>(realtime_ns() - s.sample_time_ns) * 1e-6,
                  s.mission_seq ? (" mission " + std::to_string(s.mission_seq)).c_str() : "",
                  s.faults ? "  FAULT FLAGS" : "");
    }
    std::fflush(stdout);
  }

  comms::DdsLink& link_;
  std::uint32_t convoy_id_;
  bool joystick_;
  std::mutex mu_;
  station::JoystickMap::State joy_state_ = station::JoystickMap::State::kWaiting;
  station::SendPolicy policy_;
  comms::LeaderCmd cmd_;
  std::uint32_t seq_ = 1;
  std::atomic<bool> quit_{false}, input_closed_{false};
  int bad_lines_ = 0;
  std::map<int, comms::WireState> last_;
  std::map<int, std::int64_t> last_seen_;
  std::array<comms::WireState, 32> buf_{};
};

}  // namespace

int main(int argc, char** argv) {
  std::uint32_t convoy_id = 1, domain = 42;  // convoyd's default domain
  std::string dds_config;
  double speed = 0.0, duration = 0.0;
  bool json = false;
  CLI::App app{"convoy-station: leader commands to truck 1, live convoy states"};
  app.add_option("--convoy-id", convoy_id, "convoy id (DDS partitions convoy-<id> and convoy-<id>.truck-*)")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--dds-config", dds_config, "Cyclone DDS XML (config/dds/loopback.xml, config/dds/mesh.xml)");
  app.add_option("--speed", speed, "initial target speed [m/s]")->capture_default_str()->check(runtime::finite_in(0.0, 12.0, "m/s"));
  app.add_option("--duration", duration,
                 "exit after this many seconds (0: at quit or end of input; with a duration, input ending does not stop it)")
      ->check(runtime::finite_in(0.0, 86400.0, "s"));
  app.add_flag("--json", json, "at exit, print the last state of every truck as JSON");
  std::string security_dir = "/etc/convoy/dds/station";
  bool no_security = false;
  auto* sec = app.add_option("--security", security_dir,
                             "DDS Security: the station's directory from convoy-keys (only the station's identity may "
                             "command truck 1)")
                  ->capture_default_str();
  app.add_flag("--no-security", no_security, "DDS without authentication, access control or encryption")->excludes(sec);
  std::string joystick, joystick_config = std::string(CONVOY_CONFIG_DIR) + "/joystick.yaml";
  auto* joy = app.add_option("--joystick", joystick,
                             "drive truck 1 with a gamepad: its evdev device (/dev/input/eventN), or auto (the first "
                             "with the mapped axes and dead-man button)");
  app.add_option("--joystick-config", joystick_config, "the joystick's mapping (axes, dead-man button, dead zone, timeout)")
      ->capture_default_str()
      ->needs(joy);
  app.get_option("--speed")->excludes(joy);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  // The joystick before DDS: a wrong device or file is said at once, exit code 2.
  station::JoystickMapping mapping;
  std::unique_ptr<station::EvdevJoystick> pad;
  if (!joystick.empty()) {
    try {
      mapping = station::load_joystick_config(joystick_config);
      pad = joystick == "auto" ? station::EvdevJoystick::open_auto(mapping)
                               : station::EvdevJoystick::open(joystick, mapping);
    } catch (const config::ConfigError& e) {
      std::fprintf(stderr, "convoy-station: %s\n", e.what());
      return 2;
    } catch (const station::JoystickError& e) {
      // open_auto's messages begin with "--joystick auto:" themselves.
      std::fprintf(stderr, "convoy-station: %s%s\n", joystick == "auto" ? "" : "--joystick ", e.what());
      return 2;
    }
    std::fprintf(stderr,
                 "convoy-station: joystick %s (%s): speed %s [%d, %d]%s, steer %s [%d, %d]%s, dead-man %s%s\n",
                 pad->path().c_str(), pad->name().c_str(), station::abs_name(mapping.speed.code).c_str(),
                 pad->speed_range().min, pad->speed_range().max, mapping.speed.inverted ? " inverted" : "",
                 station::abs_name(mapping.steer.code).c_str(), pad->steer_range().min, pad->steer_range().max,
                 mapping.steer.inverted ? " inverted" : "", station::key_name(mapping.deadman).c_str(),
                 pad->deadman_held() ? " (held: release and press it to drive)" : "");
  }

  comms::LinkConfig lc;
  lc.domain = domain;
  if (!dds_config.empty()) {
    if (const std::string why = comms::dds_config_problem(dds_config); !why.empty()) {
      std::fprintf(stderr, "convoy-station: %s\n", why.c_str());
      return 2;
    }
    lc.config_uri = "file://" + dds_config;
  }
  lc.convoy_id = convoy_id;
  if (!no_security) {
    if (const std::string why = comms::security_dir_problem(security_dir); !why.empty()) {
      std::fprintf(stderr, "convoy-station: %s\n", why.c_str());
      return 2;
    }
    lc.security_dir = security_dir;
  }
  lc.self = 0;
  lc.write_state = false;
  lc.read_state = true;
  // A reader's requested deadline must be at least the writer's offered one, or DDS
  // refuses the match without a word. A truck offers 3 control periods (60 ms at the
  // shipped 20 ms, up to 0.6 s at period_s 0.2); the station, which only shows states,
  // asks for 1 s and hears every truck. (With the link's default of 60 ms it heard no
  // truck running a 40 ms period at all.)
  lc.deadline_s = 1.0;
  lc.write_leader_command = true;
  std::unique_ptr<comms::DdsLink> link;
  try {
    link = std::make_unique<comms::DdsLink>(lc);
  } catch (const comms::CommsError& e) {
    std::fprintf(stderr, "convoy-station: %s\n", e.what());
    return 2;
  }
  Station station(*link, convoy_id, speed, pad != nullptr);
  std::thread input([&] { station.read_input(); });
  std::thread joy_reader;
  std::unique_ptr<station::JoystickMap> map;
  if (pad) {
    map = std::make_unique<station::JoystickMap>(mapping, pad->speed_range(), pad->steer_range());
    map->start(pad->speed_value(), pad->steer_value(), pad->deadman_held(), station::mono_s());
    joy_reader = std::thread([&] { station.read_joystick(*pad, *map, mapping.timeout_s); });
  }
  station.run(duration, json);
  input.join();
  if (joy_reader.joinable()) joy_reader.join();
  if (json) station.print_json();
  return 0;
}
