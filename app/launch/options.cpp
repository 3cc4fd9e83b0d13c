#include "convoy/config/config_dir.hpp"
#include "options.hpp"

#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "convoy/runtime/cli_checks.hpp"

namespace convoy::launch {
namespace {

// The defaults shown by --help, hence set before the flags are declared.
Options default_options(const char* argv0) {
  Options o;
  o.scenario_file = config::default_config_dir() + "/scenarios/infinity.yaml";
  o.config_file = config::default_config_dir() + "/truck.yaml";
  o.convoyd = (std::filesystem::path(argv0).parent_path() / "convoyd").string();
  return o;
}

struct RepeatedFlags {
  std::vector<std::string> kills, cuts, pauses, restarts, truck_env;
};

void declare_flags(CLI::App& app, Options& o, RepeatedFlags& repeated) {
  app.add_option("--trucks", o.trucks, "number of trucks")->capture_default_str()->check(CLI::Range(1, 32));
  app.add_option("--scenario", o.scenario_file, "scenario (path, target speed, world)")->capture_default_str();
  app.add_option("--config", o.config_file, "truck config every truck starts from")->capture_default_str();
  app.add_option("--duration", o.duration_s, "seconds of driving")->capture_default_str()->check(runtime::finite_in(1.0, 3600.0, "s"));
  app.add_flag("--netns", o.netns, "one network namespace per truck, veth pairs and a bridge (root)");
  app.add_option("--kill", repeated.kills, "I@T: SIGKILL truck I at T s");
  app.add_option("--restart", repeated.restarts,
                 "I@T[:DELAY]: SIGKILL truck I at T s and start it again DELAY s later (default 2, the unit's "
                 "RestartSec), as systemd would");
  app.add_option("--cut", repeated.cuts, "I@T1-T2: cut truck I off the network from T1 to T2 s (needs --netns)");
  app.add_option("--pause", repeated.pauses, "I@T1-T2: SIGSTOP truck I at T1 s, SIGCONT at T2 s (a stalled computer)");
  app.add_option("--truck-env", repeated.truck_env,
                 "I:NAME=VALUE: start truck I with NAME=VALUE in its environment (repeatable; e.g. "
                 "2:LD_PRELOAD=.../libclock_shift.so 2:CONVOY_CLOCK_SHIFT=0.3)");
  app.add_flag("--json", o.json, "print the result as one JSON object");
  app.add_option("--out", o.out_dir, "keep each truck's output, JSON report and field log (truckN.mcap) here (default: a temporary directory)")
      ->check(runtime::writable_dir());
  app.add_option("--convoyd", o.convoyd, "the convoyd binary")->capture_default_str();
  app.add_flag("--no-security", o.no_security,
               "run the convoy without DDS Security (by default the launcher makes throw-away keys for this run "
               "in OUT/keys with convoy-keys, and every truck and the launcher use them)");
}

bool is_truck(const std::optional<FaultEvent>& e, int trucks) { return e && e->truck >= 1 && e->truck <= trucks; }

// Fills o.faults; false after saying on stderr which flag is wrong.
bool check_faults(const RepeatedFlags& flags, Options& o) {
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
  for (const auto& r : flags.restarts) {
    auto e = parse_fault(r, FaultEvent::kRestart);
    if (!is_truck(e, o.trucks)) {
      std::fprintf(stderr, "convoy-launch: --restart '%s': expected I@T[:DELAY] with 1 <= I <= %d and 0 < DELAY <= 60\n",
                   r.c_str(), o.trucks);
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

// Fills o.truck_env; false after saying on stderr which value is wrong.
bool check_truck_env(const RepeatedFlags& flags, Options& o) {
  for (const auto& text : flags.truck_env) {
    std::string why;
    auto e = parse_truck_env(text, o.trucks, why);
    for (const auto& earlier : o.truck_env) {
      if (e && earlier.truck == e->truck && earlier.name == e->name) {
        why = e->name + " is given twice for truck " + std::to_string(e->truck);
        e.reset();
        break;
      }
    }
    if (!e) {
      std::fprintf(stderr, "convoy-launch: --truck-env '%s': %s\n", text.c_str(), why.c_str());
      return false;
    }
    o.truck_env.push_back(*e);
  }
  return true;
}

// [A-Za-z_][A-Za-z0-9_]*, in ASCII whatever the locale.
bool is_env_name(const std::string& name) {
  const auto letter = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  if (name.empty() || !letter(name[0])) return false;
  for (const char c : name) {
    if (!letter(c) && !(c >= '0' && c <= '9')) return false;
  }
  return true;
}

}  // namespace

std::optional<TruckEnv> parse_truck_env(const std::string& text, int trucks, std::string& why) {
  const std::string expected = "expected I:NAME=VALUE with 1 <= I <= " + std::to_string(trucks);
  const auto colon = text.find(':');
  const std::string index = text.substr(0, colon);
  if (colon == std::string::npos || index.empty() || index.size() > 3 ||
      index.find_first_not_of("0123456789") != std::string::npos) {
    why = expected;
    return std::nullopt;
  }
  TruckEnv e;
  e.truck = std::stoi(index);
  if (e.truck < 1 || e.truck > trucks) {
    why = "truck " + index + " is not one of the convoy's (" + expected + ")";
    return std::nullopt;
  }
  const auto equals = text.find('=', colon + 1);
  if (equals == std::string::npos) {
    why = "no '=' (" + expected + ")";
    return std::nullopt;
  }
  e.name = text.substr(colon + 1, equals - colon - 1);
  e.value = text.substr(equals + 1);
  if (!is_env_name(e.name)) {
    why = "'" + e.name + "' is not an environment variable name ([A-Za-z_][A-Za-z0-9_]*)";
    return std::nullopt;
  }
  return e;
}

std::optional<FaultEvent> parse_fault(const std::string& text, FaultEvent::Kind kind) {
  FaultEvent e{kind, 0, 0, 0, text};
  char tail = 0;  // anything after the last number makes the value malformed
  if (kind == FaultEvent::kKill) {
    if (std::sscanf(text.c_str(), "%d@%lf%c", &e.truck, &e.t0, &tail) != 2) return std::nullopt;
  } else if (kind == FaultEvent::kRestart) {
    double delay = kRestartDelayS;
    const int n = std::sscanf(text.c_str(), "%d@%lf:%lf%c", &e.truck, &e.t0, &delay, &tail);
    if (n == 2 && text.find(':') != std::string::npos) return std::nullopt;  // "I@T:" with nothing after
    if (n != 2 && n != 3) return std::nullopt;
    if (!(delay > 0.0 && delay <= 60.0)) return std::nullopt;
    e.t1 = e.t0 + delay;
  } else if (std::sscanf(text.c_str(), "%d@%lf-%lf%c", &e.truck, &e.t0, &e.t1, &tail) != 3 || !(e.t1 > e.t0)) {
    return std::nullopt;
  }
  if (!(e.t0 >= 0)) return std::nullopt;
  return e;
}

CommandLine parse_command_line(int argc, char** argv) {
  CommandLine cl{default_options(argv[0]), std::nullopt};
  RepeatedFlags repeated;
  CLI::App app{"convoy-launch: L convoyd processes with the mock HAL, talking over Cyclone DDS, checked from sim truth"};
  declare_flags(app, cl.options, repeated);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    cl.exit_code = app.exit(e) == 0 ? kExitOk : kExitUsage;
    return cl;
  }
  if (!check_faults(repeated, cl.options) || !check_truck_env(repeated, cl.options)) cl.exit_code = kExitUsage;
  return cl;
}

}  // namespace convoy::launch
