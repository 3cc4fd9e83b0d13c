#pragma once
// The convoyd processes of one run, one per truck, each simulating its own vehicle with
// the mock HAL. Everything started here is stopped here, whatever happens.
#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "options.hpp"

namespace convoy::launch {

class Netns;

struct TruckProcess {
  int index = 0;  // 1-based, as convoyd's --truck
  pid_t pid = -1;
  bool exited = false;
  int status = 0;  // from waitpid, once exited
  bool killed_by_us = false;  // a scheduled --kill, not a failure
  int restarts = 0;           // started again after a --restart's kill
  std::string json, out, err;  // its own report, stdout and stderr
};

// What every convoyd of one run is started with.
struct TruckCommand {
  std::string convoyd, config_file, scenario_file, dds_config, out_dir;
  std::string security_root;  // convoy-keys' output: truck k runs with security_root/truck-k; empty: --no-security
  int convoy_size = 0;
  std::uint32_t domain = 0, convoy_id = 0;
  std::vector<TruckEnv> env;  // --truck-env: added to (or replacing in) the launcher's environment
};

class Trucks {
 public:
  explicit Trucks(int count);

  // Each truck in its own namespace when `nets` is given. Command lines go to `log`;
  // each truck's stdout and stderr to truckI.out and truckI.err in the output directory.
  void start_all(const TruckCommand& command, const Netns* nets, std::FILE* log);
  // Collects the status of the trucks that exited; `block`: waits for all of them.
  void reap(bool block);
  // A truck that exited without being killed on schedule makes the whole run fail.
  void throw_if_one_exited_early() const;
  void kill_on_schedule(int truck);
  // Starts a truck killed on schedule again, with the same command; its stdout, stderr
  // and field log go to truckI-restartN.{out,err,mcap}, its report to truckI.json. The
  // killed process is reaped first (SIGKILL is not instant).
  // `extra`: arguments added to its command line (where its vehicle stands).
  void restart(int truck, const TruckCommand& command, const Netns* nets, std::FILE* log,
               const std::vector<std::string>& extra);
  // SIGSTOP (`stop`) or SIGCONT: the whole process stands still, as a stalled computer.
  void pause(int truck, bool stop);
  // SIGTERM (each truck stops, flushes and writes its report), SIGKILL after 5 s. A
  // paused truck is continued first, or the SIGTERM would wait for it.
  void stop_all();

  [[nodiscard]] const std::vector<TruckProcess>& all() const { return trucks_; }

 private:
  void signal_running(int sig);
  [[nodiscard]] bool all_exited() const;

  void start(TruckProcess& t, const TruckCommand& command, const Netns* nets, std::FILE* log, const std::string& stem,
             const std::vector<std::string>& extra = {});

  std::vector<TruckProcess> trucks_;
};

}  // namespace convoy::launch
