#pragma once
// What one convoy-launch run is asked to do: the command line, checked, and the faults
// it schedules. Users' scripts depend on the flags, the messages and the exit codes.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace convoy::launch {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // a truck failed to start or exited badly
inline constexpr int kExitUsage = 2;

// A fault on the schedule: SIGKILL a truck at t0, cut its link over [t0, t1), or stop
// its process over [t0, t1) (SIGSTOP, then SIGCONT: a stalled computer whose vehicle
// drives on). Times are seconds on the launch clock; `text` is the flag's value as given.
struct FaultEvent {
  // kRestart: SIGKILL at t0, started again at t1 (t0 + the delay: convoyd@.service's RestartSec).
  enum Kind { kKill, kCut, kPause, kRestart } kind;
  int truck;
  double t0, t1;
  std::string text;
  bool started = false, ended = false;
  std::int64_t real_at = 0;  // CLOCK_REALTIME when it happened: detection delays count from here
};

// "kill", "cut" or "pause", as the flags and the report name them.
[[nodiscard]] inline const char* fault_name(FaultEvent::Kind k) {
  return k == FaultEvent::kKill ? "kill" : k == FaultEvent::kCut ? "cut" : k == FaultEvent::kPause ? "pause" : "restart";
}

// One variable added to one truck's environment (--truck-env I:NAME=VALUE), over what
// the launcher's own environment holds.
struct TruckEnv {
  int truck = 0;
  std::string name, value;
};

struct Options {
  int trucks = 3;
  std::string scenario_file;
  std::string config_file;
  double duration_s = 30.0;
  bool netns = false;
  bool json = false;
  std::vector<FaultEvent> faults;  // the kills, the cuts, then the pauses, each in the order given
  std::string out_dir;             // empty: a temporary directory
  std::string convoyd;
  std::vector<TruckEnv> truck_env;  // in the order given
  bool no_security = false;        // plain DDS; by default throw-away DDS Security keys in OUT/keys
};

// Set when there is nothing to run: --help (kExitOk), or a usage error already
// explained on stderr (kExitUsage).
struct CommandLine {
  Options options;
  std::optional<int> exit_code;
};

[[nodiscard]] CommandLine parse_command_line(int argc, char** argv);

// "I@T" for a kill, "I@T1-T2" with T1 < T2 for a cut or a pause, "I@T[:DELAY]" for a
// restart (DELAY in (0, 60] s, default kRestartDelayS); the truck index is not checked.
inline constexpr double kRestartDelayS = 2.0;  // systemd/convoyd@.service's RestartSec
[[nodiscard]] std::optional<FaultEvent> parse_fault(const std::string& text, FaultEvent::Kind kind);

// "I:NAME=VALUE" with 1 <= I <= `trucks` and NAME a variable name ([A-Za-z_][A-Za-z0-9_]*);
// VALUE is the rest, '=' and ':' included, and may be empty. Otherwise nullopt and
// `why` says what is wrong.
[[nodiscard]] std::optional<TruckEnv> parse_truck_env(const std::string& text, int trucks, std::string& why);

}  // namespace convoy::launch
