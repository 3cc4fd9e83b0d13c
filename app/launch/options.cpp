#include "options.hpp"

#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "convoy/runtime/cli_checks.hpp"

namespace convoy::launch {
namespace {

// The defaults shown by --help, hence set before the flags are declared.
Options default_options(const char* argv0) {
  Options o;
  o.scenario_file = std::string(CONVOY_CONFIG_DIR) + "/scenarios/infinity.yaml";
  o.config_file = std::string(CONVOY_CONFIG_DIR) + "/truck.yaml";
  o.convoyd = (std::filesystem::path(argv0).parent_path() / "convoyd").string();
  return o;
}

struct FaultFlags {
  std::vector<std::string> kills, cuts, pauses;
};

void declare_flags(CLI::App& app, Options& o, FaultFlags& faults) {
  app.add_option("--trucks", o.trucks, "number of trucks")->capture_default_str()->check(CLI::Range(1, 32));
  app.add_option("--scenario", o.scenario_file, "scenario (path, target speed, world)")->capture_default_str();
  app.add_option("--config", o.config_file, "truck config every truck starts from")->capture_default_str();
  app.add_option("--duration", o.duration_s, "seconds of driving")->capture_default_str()->check(runtime::finite_in(1.0, 3600.0, "s"));
  app.add_flag("--netns", o.netns, "one network namespace per truck, veth pairs and a bridge (root)");
  app.add_option("--kill", faults.kills, "I@T: SIGKILL truck I at T s");
  app.add_option("--cut", faults.cuts, "I@T1-T2: cut truck I off the network from T1 to T2 s (needs --netns)");
  app.add_option("--pause", faults.pauses, "I@T1-T2: SIGSTOP truck I at T1 s, SIGCONT at T2 s (a stalled computer)");
  app.add_flag("--json", o.json, "print the result as one JSON object");
  app.add_option("--out", o.out_dir, "keep each truck's output, JSON report and field log (truckN.mcap) here (default: a temporary directory)")
      ->check(runtime::writable_dir());
  app.add_option("--convoyd", o.convoyd, "the convoyd binary")->capture_default_str();
}

bool is_truck(const std::optional<FaultEvent>& e, int trucks) { return e && e->truck >= 1 && e->truck <= trucks; }

// Fills o.faults; false after saying on stderr which flag is wrong.
bool check_faults(const FaultFlags& flags, Options& o) {
  for (const auto& k : flags.kills) {
    auto e = parse_fault(k, FaultEvent::kKill);
    if (!is_truck(e, o.trucks)) {
      std::fprintf(stderr, "convoy-launch: --kill '%s': expected I@T with 1 <= I <= %d\n", k.c_str(), o.trucks);
      return false;
    }
    o.faults.push_back(*e);
  }
  for (const auto& c : flags.cuts) {
    auto e = parse_fault(c, FaultEvent::kCut);
    if (!is_truck(e, o.trucks)) {
      std::fprintf(stderr, "convoy-launch: --cut '%s': expected I@T1-T2 with 1 <= I <= %d and T1 < T2\n", c.c_str(),
                   o.trucks);
      return false;
    }
    if (!o.netns) {
      std::fprintf(stderr, "convoy-launch: --cut needs --netns (a cut is a link going down)\n");
      return false;
    }
    o.faults.push_back(*e);
  }
  for (const auto& p : flags.pauses) {
    auto e = parse_fault(p, FaultEvent::kPause);
    if (!is_truck(e, o.trucks)) {
      std::fprintf(stderr, "convoy-launch: --pause '%s': expected I@T1-T2 with 1 <= I <= %d and T1 < T2\n", p.c_str(),
                   o.trucks);
      return false;
    }
    o.faults.push_back(*e);
  }
  return true;
}

}  // namespace

std::optional<FaultEvent> parse_fault(const std::string& text, FaultEvent::Kind kind) {
  FaultEvent e{kind, 0, 0, 0, text};
  char tail = 0;  // anything after the last number makes the value malformed
  if (kind == FaultEvent::kKill) {
    if (std::sscanf(text.c_str(), "%d@%lf%c", &e.truck, &e.t0, &tail) != 2) return std::nullopt;
  } else if (std::sscanf(text.c_str(), "%d@%lf-%lf%c", &e.truck, &e.t0, &e.t1, &tail) != 3 || !(e.t1 > e.t0)) {
    return std::nullopt;
  }
  if (!(e.t0 >= 0)) return std::nullopt;
  return e;
}

CommandLine parse_command_line(int argc, char** argv) {
  CommandLine cl{default_options(argv[0]), std::nullopt};
  FaultFlags faults;
  CLI::App app{"convoy-launch: L convoyd processes with the mock HAL, talking over Cyclone DDS, checked from sim truth"};
  declare_flags(app, cl.options, faults);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    cl.exit_code = app.exit(e) == 0 ? kExitOk : kExitUsage;
    return cl;
  }
  if (!check_faults(faults, cl.options)) cl.exit_code = kExitUsage;
  return cl;
}

}  // namespace convoy::launch
