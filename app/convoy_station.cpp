// convoy-station: the base station. Sends truck 1 the leader command (a target speed,
// a new mission as waypoints, or joystick-style speed and steering) and shows the
// convoy's live states and modes.
//
//   convoy-station [--convoy-id N] [--domain D] [--dds-config FILE] [--speed V]
//                  [--duration S] [--json]
//
// Commands on stdin, one per line:
//   speed V              target speed for the convoy [m/s]
//   joy V STEER          drive truck 1 directly: speed [m/s], steering [rad]
//   waypoints X,Y X,Y..  a new mission path through these points (mission frame, m)
//   stop                 target speed 0
//   quit
// The command is re-sent twice a second: truck 1 stops when it has not heard the
// station for a second, once it has heard it at all.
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
#include <nlohmann/json.hpp>

#include "convoy/comms/dds_link.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoy/runtime/mode_machine.hpp"

namespace {

using namespace convoy;

using runtime::realtime_ns;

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
    if (!(in >> v) || !std::isfinite(v) || v < 0.0 || v > 12.0) return "speed: expected a number in [0, 12] m/s";
    cmd.kind = 0;
    cmd.target_speed = v;
    cmd.steer = 0.0;
    cmd.waypoints.clear();
    return "";
  }
  if (word == "joy") {
    double v = 0, steer = 0;
    if (!(in >> v >> steer) || !std::isfinite(v) || !std::isfinite(steer) || v < 0.0 || v > 12.0 ||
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
    if (w.size() < 2 || w.size() > 512) return "waypoints: expected 2 to 512 points";
    cmd.kind = 0;
    cmd.steer = 0.0;
    cmd.waypoints = w;
    return "";
  }
  return "unknown command '" + word + "' (speed V | joy V STEER | waypoints X,Y ... | stop | quit)";
}

}  // namespace

int main(int argc, char** argv) {
  std::uint32_t convoy_id = 1, domain = 0;
  std::string dds_config;
  double speed = 0.0, duration = 0.0;
  bool json = false;
  CLI::App app{"convoy-station: leader commands to truck 1, live convoy states"};
  app.add_option("--convoy-id", convoy_id, "convoy id (DDS partitions convoy-<id> and convoy-<id>.truck-*)")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--dds-config", dds_config, "Cyclone DDS XML (config/dds/loopback.xml, config/dds/mesh.xml)");
  app.add_option("--speed", speed, "initial target speed [m/s]")->capture_default_str()->check(CLI::Range(0.0, 12.0));
  app.add_option("--duration", duration,
                 "exit after this many seconds (0: at quit or end of input; with a duration, input ending does not stop it)");
  app.add_flag("--json", json, "at exit, print the last state of every truck as JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  comms::LinkConfig lc;
  lc.domain = domain;
  if (!dds_config.empty()) lc.config_uri = "file://" + dds_config;
  lc.convoy_id = convoy_id;
  lc.self = 0;
  lc.write_state = false;
  lc.read_state = true;
  lc.write_leader_command = true;
  std::unique_ptr<comms::DdsLink> link;
  try {
    link = std::make_unique<comms::DdsLink>(lc);
  } catch (const comms::CommsError& e) {
    std::fprintf(stderr, "convoy-station: %s\n", e.what());
    return 2;
  }

  std::mutex mu;  // the station is not real-time: a mutex between stdin and the sender is fine
  comms::LeaderCmd cmd;
  cmd.convoy_id = convoy_id;
  cmd.kind = 0;
  cmd.target_speed = speed;
  std::uint32_t seq = 1;
  std::atomic<bool> quit{false};
  int bad_lines = 0;

  // stdin is read with read(2) into our own buffer: every complete line is handled,
  // however many arrive at once and however long (512 waypoints).
  std::atomic<bool> input_closed{false};
  std::thread input([&] {
    std::string pending;
    char chunk[4096];
    while (!quit) {
      pollfd p{0, POLLIN, 0};
      if (poll(&p, 1, 200) <= 0) continue;
      const ssize_t n = read(0, chunk, sizeof chunk);
      if (n <= 0) break;  // end of input
      pending.append(chunk, static_cast<std::size_t>(n));
      for (std::size_t nl = pending.find('\n'); nl != std::string::npos; nl = pending.find('\n')) {
        const std::string line = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        std::lock_guard<std::mutex> lock(mu);
        bool q = false;
        comms::LeaderCmd next = cmd;
        const std::string err = apply(line, next, q);
        if (!err.empty()) {
          ++bad_lines;
          std::fprintf(stderr, "convoy-station: %s\n", err.c_str());
          continue;
        }
        if (q) {
          quit = true;
          break;
        }
        cmd = next;
        ++seq;  // a changed command; a mission is rebuilt once per sequence number
      }
    }
    input_closed = true;
  });

  std::map<int, comms::WireState> last;
  std::map<int, std::int64_t> last_seen;
  std::array<comms::WireState, 32> buf{};
  const auto t0 = std::chrono::steady_clock::now();
  double next_send = 0.0, next_show = 0.0;
  while (!quit) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (duration > 0.0 && t >= duration) break;
    if (duration <= 0.0 && input_closed) break;  // without --duration, end of input ends the station
    for (int n = link->take_states(buf.data(), static_cast<int>(buf.size())); n > 0;
         n = link->take_states(buf.data(), static_cast<int>(buf.size()))) {
      for (int k = 0; k < n; ++k) {
        const auto& s = buf[static_cast<std::size_t>(k)];
        if (s.convoy_id != convoy_id) continue;
        last[s.truck] = s;
        last_seen[s.truck] = realtime_ns();
      }
    }
    if (t >= next_send) {
      next_send = t + 0.5;
      std::lock_guard<std::mutex> lock(mu);
      cmd.seq = seq;
      cmd.sample_time_ns = realtime_ns();
      (void)link->publish(cmd);
    }
    if (!json && t >= next_show) {
      next_show = t + 1.0;
      std::lock_guard<std::mutex> lock(mu);
      std::printf("t=%6.1f s  command: %s %.2f m/s%s\n", t, cmd.kind == 1 ? "joystick" : "target", cmd.target_speed,
                  cmd.waypoints.empty() ? "" : (" on " + std::to_string(cmd.waypoints.size()) + " waypoints").c_str());
      for (const auto& [truck, s] : last) {
        std::printf("  truck %2d  %-15s v %5.2f m/s  v_t %5.2f  (%8.2f, %8.2f)  s %8.1f m  age %5.0f ms%s%s\n", truck,
                    runtime::to_string(static_cast<runtime::RunMode>(s.mode)), s.speed, s.target_speed, s.px, s.py,
                    s.path_s, static_cast<double>(realtime_ns() - s.sample_time_ns) * 1e-6,
                    s.mission_seq ? (" mission " + std::to_string(s.mission_seq)).c_str() : "",
                    s.faults ? "  FAULT FLAGS" : "");
      }
      std::fflush(stdout);
    }
  }
  quit = true;
  input.join();
  if (json) {
    nlohmann::json trucks = nlohmann::json::array();
    for (const auto& [truck, s] : last) {
      trucks.push_back({{"truck", truck},
                        {"mode", runtime::to_string(static_cast<runtime::RunMode>(s.mode))},
                        {"speed", s.speed},
                        {"target_speed", s.target_speed},
                        {"px", s.px},
                        {"py", s.py},
                        {"mission", s.mission_seq},
                        {"age_ms", static_cast<double>(realtime_ns() - last_seen[truck]) * 1e-6}});
    }
    std::printf("%s\n", nlohmann::json{{"trucks", trucks}, {"bad_lines", bad_lines}, {"commands_sent", seq}}.dump().c_str());
  }
  return 0;
}
