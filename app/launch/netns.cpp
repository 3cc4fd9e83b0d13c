#include "netns.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <utility>

namespace convoy::launch {
namespace {

// Runs a command, waits for it; true on exit 0. Output goes to `log`.
bool run_command(const std::vector<std::string>& argv, std::FILE* log) {
  std::string line;
  for (const auto& a : argv) line += a + " ";
  if (log) std::fprintf(log, "+ %s\n", line.c_str());
  const pid_t pid = fork();
  if (pid == 0) {
    if (log) {
      dup2(fileno(log), 1);
      dup2(fileno(log), 2);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// Whether `pid` is a running convoy-launch other than this process. Its comm is the
// binary's name (at most 15 characters; "convoy-launch" is 13).
bool launcher_alive(long pid) {
  if (pid <= 0 || pid == static_cast<long>(getpid())) return false;
  std::ifstream f("/proc/" + std::to_string(pid) + "/comm");
  std::string comm;
  return f && std::getline(f, comm) && comm == "convoy-launch";
}

}  // namespace

int Netns::remove_stale(std::FILE* log) {
  const std::regex ns_name("cvl([0-9]{1,9})-(hub|t[0-9]+)");
  const std::regex veth_name("cvl([0-9]{1,9})[th][0-9]+");
  int removed = 0;
  std::error_code ec;
  auto stale = [&](const std::string& name, const std::regex& re, long& pid) {
    std::smatch m;
    if (!std::regex_match(name, m, re)) return false;
    pid = std::strtol(m[1].str().c_str(), nullptr, 10);
    return !launcher_alive(pid);
  };
  for (const auto& e : std::filesystem::directory_iterator("/var/run/netns", ec)) {
    const std::string name = e.path().filename().string();
    long pid = 0;
    if (!stale(name, ns_name, pid)) continue;
    std::fprintf(stderr, "convoy-launch: removing network namespace %s, left by launcher pid %ld (gone)\n",
                 name.c_str(), pid);
    if (run_command({"ip", "netns", "del", name}, log)) ++removed;
  }
  // A pair still in this namespace: its launcher died during the set-up.
  for (const auto& e : std::filesystem::directory_iterator("/sys/class/net", ec)) {
    const std::string name = e.path().filename().string();
    long pid = 0;
    if (stale(name, veth_name, pid)) (void)run_command({"ip", "link", "del", name}, log);
  }
  return removed;
}

Netns::Netns(std::string tag, int trucks, std::FILE* log) : tag_(std::move(tag)), log_(log) {
  try {
    build(trucks);
  } catch (...) {
    teardown();  // the destructor does not run for a half-built object
    throw;
  }
}

Netns::~Netns() { teardown(); }

std::string Netns::namespace_of(int truck) const { return tag_ + "-t" + std::to_string(truck); }

std::string Netns::veth_of(int truck) const { return tag_ + "t" + std::to_string(truck); }

bool Netns::set_link(int truck, bool up) {
  return run_command({"ip", "-n", namespace_of(truck), "link", "set", veth_of(truck), up ? "up" : "down"}, log_);
}

void Netns::enter(int truck) const {
  const std::string path = "/var/run/netns/" + namespace_of(truck);
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) throw std::runtime_error("cannot enter " + path);
  close(fd);
}

void Netns::build(int trucks) {
  auto ip = [&](std::vector<std::string> a) {
    a.insert(a.begin(), "ip");
    if (!run_command(a, log_)) throw std::runtime_error("netns set-up failed at: ip " + a[1] + " " + a[2] + " ...");
  };
  hub_ = tag_ + "-hub";
  ip({"netns", "add", hub_});
  made_.push_back(hub_);
  ip({"-n", hub_, "link", "add", "br0", "type", "bridge"});
  ip({"-n", hub_, "link", "set", "br0", "up"});
  for (int i = 0; i <= trucks; ++i) {  // 0: the launcher's own (checker, leader command)
    const std::string ns = namespace_of(i);
    ip({"netns", "add", ns});
    made_.push_back(ns);
    const std::string a = veth_of(i), b = tag_ + "h" + std::to_string(i);
    veths_.push_back(a);
    ip({"link", "add", a, "type", "veth", "peer", "name", b});
    ip({"link", "set", a, "netns", ns});
    ip({"link", "set", b, "netns", hub_});
    ip({"-n", hub_, "link", "set", b, "master", "br0"});
    ip({"-n", hub_, "link", "set", b, "up"});
    ip({"-n", ns, "addr", "add", "10.201.0." + std::to_string(i + 1) + "/24", "dev", a});
    ip({"-n", ns, "link", "set", a, "up"});
    ip({"-n", ns, "link", "set", "lo", "up"});
  }
}

void Netns::teardown() {
  for (auto it = made_.rbegin(); it != made_.rend(); ++it) run_command({"ip", "netns", "del", *it}, log_);
  made_.clear();
  // A veth pair still in this namespace (set-up failed before moving it) goes too;
  // deleting one end deletes both. Pairs already moved went with their namespaces.
  for (const auto& v : veths_) {
    if (std::filesystem::exists("/sys/class/net/" + v)) run_command({"ip", "link", "del", v}, log_);
  }
  veths_.clear();
}

}  // namespace convoy::launch
