#include "trucks.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <thread>
#include <utility>

#include "netns.hpp"

namespace convoy::launch {
namespace {

std::vector<std::string> convoyd_argv(const TruckCommand& c, const TruckProcess& t, const std::string& log) {
  std::vector<std::string> argv{c.convoyd,
          "--hal", "mock",
          "--config", c.config_file,
          "--scenario", c.scenario_file,
          "--truck", std::to_string(t.index),
          "--convoy-size", std::to_string(c.convoy_size),
          "--domain", std::to_string(c.domain),
          "--convoy-id", std::to_string(c.convoy_id),
          "--dds-config", c.dds_config,
          "--profile-json", t.json,
          "--log", log};
  if (c.security_root.empty()) {
    argv.emplace_back("--no-security");
  } else {
    argv.emplace_back("--security");
    argv.push_back(c.security_root + "/truck-" + std::to_string(t.index));
  }
  return argv;
}

// The launcher's environment with truck `truck`'s --truck-env variables set: a variable
// of the same name is replaced. Made before fork: the child only execs.
std::vector<std::string> truck_environment(const std::vector<TruckEnv>& env, int truck) {
  std::vector<std::string> out;
  const auto ours = [&](const std::string& entry) {
    for (const auto& e : env) {
      if (e.truck == truck && entry.size() > e.name.size() && entry.compare(0, e.name.size(), e.name) == 0 &&
          entry[e.name.size()] == '=') {
        return true;
      }
    }
    return false;
  };
  for (char** p = environ; *p != nullptr; ++p) {
    if (!ours(*p)) out.emplace_back(*p);
  }
  for (const auto& e : env) {
    if (e.truck == truck) out.push_back(e.name + "=" + e.value);
  }
  return out;
}

void log_command(std::FILE* log, int truck, const std::vector<TruckEnv>& env, const std::vector<std::string>& argv) {
  std::fprintf(log, "+ truck %d:", truck);
  for (const auto& e : env) {
    if (e.truck == truck) std::fprintf(log, " %s=%s", e.name.c_str(), e.value.c_str());
  }
  for (const auto& s : argv) std::fprintf(log, " %s", s.c_str());
  std::fprintf(log, "\n");
  std::fflush(log);  // before fork: the child must not inherit unwritten lines
}

// The child dies with the launcher: PR_SET_PDEATHSIG, set between fork and exec, sends
// it SIGKILL when the thread that forked it (the launcher's main thread) ends, however
// it ends (a SIGKILL of convoy-launch included). SIGKILL, not SIGTERM: a paused truck
// would keep a SIGTERM pending for ever. `ip netns exec` execs convoyd in the same
// process without setuid or file capabilities, so the setting survives both execs. A
// launcher that died before prctl ran is caught by comparing getppid() with its pid.
pid_t spawn(std::vector<std::string> argv, std::vector<std::string> env, const std::string& out, const std::string& err) {
  std::vector<char*> args, envp;
  for (auto& s : argv) args.push_back(s.data());
  args.push_back(nullptr);
  for (auto& s : env) envp.push_back(s.data());
  envp.push_back(nullptr);
  const pid_t launcher = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != launcher) _exit(126);
    const int fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fo, 1);
    dup2(fe, 2);
    execvpe(args[0], args.data(), envp.data());
    _exit(127);
  }
  return pid;
}

}  // namespace

Trucks::Trucks(int count) : trucks_(static_cast<std::size_t>(count)) {}

void Trucks::start_all(const TruckCommand& command, const Netns* nets, std::FILE* log) {
  for (std::size_t k = 0; k < trucks_.size(); ++k) {
    TruckProcess& t = trucks_[k];
    t.index = static_cast<int>(k) + 1;
    const std::string stem = command.out_dir + "/truck" + std::to_string(t.index);
    t.json = stem + ".json";
    start(t, command, nets, log, stem);
  }
}

void Trucks::restart(int truck, const TruckCommand& command, const Netns* nets, std::FILE* log,
                     const std::vector<std::string>& extra) {
  TruckProcess& t = trucks_[static_cast<std::size_t>(truck - 1)];
  if (t.pid > 0 && !t.exited) {
    int st = 0;
    if (waitpid(t.pid, &st, 0) == t.pid) t.status = st;
  }
  ++t.restarts;
  t.exited = false;
  t.killed_by_us = false;
  t.status = 0;
  start(t, command, nets, log, command.out_dir + "/truck" + std::to_string(t.index) + "-restart" + std::to_string(t.restarts),
        extra);
}

void Trucks::start(TruckProcess& t, const TruckCommand& command, const Netns* nets, std::FILE* log,
                   const std::string& stem, const std::vector<std::string>& extra) {
  t.out = stem + ".out";
  t.err = stem + ".err";
  std::vector<std::string> argv;
  if (nets) argv = {"ip", "netns", "exec", nets->namespace_of(t.index)};
  // The field log (MCAP): convoy-log info, metrics and export read it.
  const auto convoyd = convoyd_argv(command, t, stem + ".mcap");
  argv.insert(argv.end(), convoyd.begin(), convoyd.end());
  argv.insert(argv.end(), extra.begin(), extra.end());
  log_command(log, t.index, command.env, argv);
  t.pid = spawn(std::move(argv), truck_environment(command.env, t.index), t.out, t.err);
  std::fprintf(log, "  truck %d pid %d\n", t.index, static_cast<int>(t.pid));
  std::fflush(log);
}

void Trucks::reap(bool block) {
  for (auto& t : trucks_) {
    if (t.pid <= 0 || t.exited) continue;
    int st = 0;
    if (waitpid(t.pid, &st, block ? 0 : WNOHANG) == t.pid) {
      t.exited = true;
      t.status = st;
    }
  }
}

void Trucks::throw_if_one_exited_early() const {
  for (const auto& t : trucks_) {
    if (t.exited && !t.killed_by_us) {
      throw std::runtime_error("truck " + std::to_string(t.index) + " exited early; see " + t.err);
    }
  }
}

void Trucks::kill_on_schedule(int truck) {
  TruckProcess& t = trucks_[static_cast<std::size_t>(truck - 1)];
  t.killed_by_us = true;
  if (t.pid > 0) kill(t.pid, SIGKILL);  // never kill(-1): a truck that failed to fork
}

void Trucks::pause(int truck, bool stop) {
  const TruckProcess& t = trucks_[static_cast<std::size_t>(truck - 1)];
  if (t.pid > 0 && !t.exited) kill(t.pid, stop ? SIGSTOP : SIGCONT);
}

void Trucks::signal_running(int sig) {
  for (auto& t : trucks_) {
    if (t.pid > 0 && !t.exited) kill(t.pid, sig);
  }
}

bool Trucks::all_exited() const {
  for (const auto& t : trucks_) {
    if (!t.exited && t.pid > 0) return false;
  }
  return true;
}

void Trucks::stop_all() {
  signal_running(SIGTERM);
  signal_running(SIGCONT);  // a truck still paused takes the SIGTERM now
  for (int k = 0; k < 100; ++k) {
    reap(false);
    if (all_exited()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  signal_running(SIGKILL);
  reap(true);
}

}  // namespace convoy::launch
