// phantom_truck: a neighbour that exists only on the wire. It joins a convoy as truck K
// and publishes well-formed NeighbourStates for it: a truck `--behind` metres behind truck
// K-1 on its heading (or `--ahead` metres ahead of truck K+1), at its speed, with fresh
// sample times and rising sequence numbers, so every message passes every check of the
// neighbour table. There is no truck there: no vehicle, no SimTruth, nothing a LiDAR can
// see. Tests start it beside a real convoyd to prove that the LiDAR check of the
// neighbours' claims catches what the messages cannot show.
//
// It is also the attacker of the security tests: `--security DIR` gives it an identity
// (another truck's, say), `--claim J` writes truck J's index into its samples while it
// publishes in truck K's partition, and `--command` publishes joystick LeaderCommands
// (10 m/s, full steer) instead of states. DDS Security refusing one of its writers ends
// it with exit 2 and DDS's word for it.
//
// At the end it prints one JSON line: {"published":N,"heard":M}
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "convoy/comms/dds_link.hpp"

namespace {

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"phantom_truck: publishes a convoy neighbour that is not there"};
  std::uint32_t domain = 0, convoy_id = 1;
  std::string config;
  int truck = 2, convoy_size = 2;
  double offset_m = 3.0, duration_s = 5.0, rate_hz = 50.0;
  std::string security;
  int claim = 0;
  bool command = false;
  app.add_option("--security", security, "DDS Security identity directory (convoy-keys); default: none");
  app.add_option("--claim", claim, "the truck index its samples carry (default: --truck)")
      ->check(CLI::Range(1, convoy::comms::kMaxTrucks));
  app.add_flag("--command", command, "publish joystick leader commands (10 m/s, full steer) instead of states");
  app.add_option("--domain", domain, "DDS domain");
  app.add_option("--dds-config", config, "Cyclone XML file");
  app.add_option("--convoy-id", convoy_id, "convoy id");
  app.add_option("--truck", truck, "the index it claims")->check(CLI::Range(1, convoy::comms::kMaxTrucks));
  app.add_option("--convoy-size", convoy_size, "trucks in the convoy")->check(CLI::Range(1, convoy::comms::kMaxTrucks));
  app.add_option("--behind", offset_m, "metres behind truck K-1 (or ahead of truck K+1 for K = 1)");
  app.add_option("--duration", duration_s, "seconds to publish");
  app.add_option("--rate", rate_hz, "messages per second")->check(CLI::Range(1.0, 1000.0));
  CLI11_PARSE(app, argc, argv);
  try {
    convoy::comms::LinkConfig lc;
    lc.domain = domain;
    if (!config.empty()) lc.config_uri = "file://" + config;
    lc.convoy_id = convoy_id;
    lc.self = truck;
    lc.convoy_size = convoy_size;
    lc.security_dir = security;
    lc.write_state = !command;
    lc.write_leader_command = command;
    convoy::comms::DdsLink link(lc);
    if (claim == 0) claim = truck;
    const int anchor = truck > 1 ? truck - 1 : truck + 1;  // the real truck it places itself by
    const double sign = truck > 1 ? -1.0 : 1.0;
    // Until it hears truck K-1 (an outsider never does) it claims a place of its own.
    convoy::comms::WireState heard{}, buf[16];
    heard.convoy_id = convoy_id;
    heard.speed = heard.target_speed = 3.0;
    heard.px = -sign * offset_m;
    long published = 0, n_heard = 0;
    std::uint32_t seq = 0;
    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
    while (std::chrono::steady_clock::now() < end) {
      for (int n = link.take_states(buf, 16); n > 0; n = link.take_states(buf, 16)) {
        for (int k = 0; k < n; ++k) {
          if (buf[k].truck == anchor && buf[k].convoy_id == convoy_id) {
            heard = buf[k];
            ++n_heard;
          }
        }
      }
      if (command) {
        convoy::comms::LeaderCmd c;
        c.convoy_id = convoy_id;
        c.seq = ++seq;
        c.sample_time_ns = realtime_ns();
        c.kind = 1;
        c.target_speed = 10.0;
        c.steer = 0.5;
        if (link.publish(c)) ++published;
      } else {
        convoy::comms::WireState w = heard;
        w.truck = static_cast<std::uint8_t>(claim);
        w.seq = ++seq;
        w.px = heard.px + sign * offset_m * std::cos(heard.yaw);
        w.py = heard.py + sign * offset_m * std::sin(heard.yaw);
        w.path_s = heard.path_s + sign * offset_m;
        w.accel = 0.0;
        w.mode = 2;  // CONVOY
        w.faults = 0;
        w.sample_time_ns = realtime_ns();
        w.publish_time_ns = w.sample_time_ns;
        if (link.publish(w)) ++published;
      }
      std::this_thread::sleep_for(period);
    }
    std::printf("{\"published\":%ld,\"heard\":%ld}\n", published, n_heard);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phantom_truck: %s\n", e.what());
    return 2;
  }
  return 0;
}
