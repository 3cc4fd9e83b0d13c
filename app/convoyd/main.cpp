// convoyd: one truck's whole stack as one statically scheduled real-time process.
//
//   convoyd --config FILE --hal NAME [--scenario FILE] [--profile SECONDS] ...
//
// init (setup.cpp): parse the config and the scenario, build the truck, the HAL backend
// and the DDS link, then one thread per row of the schedule (schedule.hpp), each of which
// applies its priority and CPU, prefaults its stack and waits. Everything that allocates
// or can fail happens there, before any actuator is touched.
// run (run.cpp): release the tasks on one common start time; the main thread only waits
// for signals. SIGINT/SIGTERM: stop command to the actuators, join, report, exit 0.
// SIGUSR1: reset out of SAFE_STOP (only once its cause is gone).
#include <string>

#include <CLI/CLI.hpp>

#include "convoy/hal/factory.hpp"
#include "convoy/runtime/cli_checks.hpp"
#include "convoyd/run.hpp"

namespace {

using namespace convoy;

std::string backend_list() {
  std::string list;
  for (const auto n : hal::backend_names()) list += (list.empty() ? "" : ", ") + std::string(n);
  return list;
}

}  // namespace

int main(int argc, char** argv) {
  convoyd::Options o;
  CLI::App app{"convoyd: one truck's convoy stack as a statically scheduled real-time process"};
  app.add_option("--config", o.config_file, "truck config (YAML; names its controller file)")->capture_default_str();
  app.add_option("--hal", o.hal, "HAL backend (overrides the truck file's `hal`): " + backend_list());
  app.add_option("--scenario", o.scenario_file, "scenario: path, target speed, world (mock HAL)")
      ->capture_default_str();
  app.add_option("--profile", o.profile_s, "run this many seconds, then print the timing table and exit")
      ->check(runtime::finite_in(0.0, 86400.0, "s"));
  app.add_option("--profile-json", o.profile_json, "write the timing figures and run summary as JSON")
      ->check(runtime::writable_file());
  app.add_option("--log", o.log_file,
                 "FILE.mcap: write the field log (every period's inputs and outputs, mode changes, neighbour samples, "
                 "grids, counters; convoy-log reads it); FILE.csv: one line per control period")
      ->check(runtime::writable_file());
  app.add_option("--log-dir", o.log_dir, "write the field log into DIR as convoyd-truck<k>-<UTC start>.mcap");
  app.add_flag("--status", o.status, "print a status line every second (stderr)");
  app.add_option("--seed", o.seed, "mock HAL noise seed")->capture_default_str()->check(runtime::whole_in(0, 1ull << 53));
  app.add_option("--inject-stall", o.inject_stall,
                 "fault injection: T:MS stalls the control task once, T s after start, for MS ms");
  app.add_option("--truck", o.truck, "this truck's place in the convoy (overrides truck.index)");
  app.add_option("--convoy-size", o.convoy_size, "trucks in the convoy (overrides truck.convoy_size)");
  app.add_option("--convoy-id", o.convoy_id, "convoy id; also the DDS partitions convoy-<id> and convoy-<id>.truck-<index>")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS XML (config/dds/loopback.xml, config/dds/mesh.xml)");
  app.add_option("--comms", o.comms, "neighbour link: dds or off")->capture_default_str();
  auto* sec = app.add_option("--security", o.security_dir,
                             "DDS Security: this truck's directory from convoy-keys (key, certificate, CAs, signed "
                             "governance and permissions); default /etc/convoy/dds/truck-<index>");
  app.add_flag("--no-security", o.no_security,
               "DDS without authentication, access control or encryption (anyone on the network can speak for "
               "any truck: for comparison and benches only)")
      ->excludes(sec);
  app.add_option("--inject-bus-off", o.inject_bus_off,
                 "fault injection (mock HAL): T:MS takes the simulated CAN bus off T s after start for MS ms");
  app.add_option("--can-capture", o.can_capture, "mock HAL: write the simulated CAN bus to FILE as candump -l")
      ->check(runtime::writable_file());
  app.add_option("--inject-alloc", o.inject_alloc_s,
                 "fault injection: one heap allocation in the control task T s after start")
      ->check(runtime::finite_in(0.0, 86400.0, "s"));
  app.add_option("--mock-start", o.mock_start,
                 "mock HAL: X,Y,YAW [m, m, rad] where the simulated vehicle stands at start, instead of its place "
                 "in the scenario (a truck restarted where it stopped)");
  app.add_option("--inject-slow-start", o.inject_slow_start_ms,
                 "fault injection: start-up takes MS ms longer, after the HAL is configured (a device slow to "
                 "answer); SIGTERM must still stop it")
      ->check(runtime::finite_in(0.0, 3.6e6, "ms"));
  for (int k = 0; k < argc; ++k) o.command_line += (k ? " " : "") + std::string(argv[k]);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? convoyd::kExitOk : convoyd::kExitStartup;
  }
  return convoyd::run(o);
}
