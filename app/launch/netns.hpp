#pragma once
// With --netns every truck runs in a network namespace of its own, joined by a veth
// pair to a bridge in a hub namespace, so the trucks talk real UDP to each other and a
// cut is a link going down. Namespace 0 is the launcher's own (checker, leader command).
#include <cstdio>
#include <string>
#include <vector>

namespace convoy::launch {

// Namespaces, veth pairs and the bridge, torn down by the destructor. Every `ip`
// command and its output goes to `log`. Set-up failures throw std::runtime_error.
// Names carry the launcher's pid (`tag` is "cvl<pid>"): a launcher killed with SIGKILL
// cannot tear its namespaces down, so the next one removes those of launchers that are
// gone (remove_stale) before it builds its own.
class Netns {
 public:
  Netns(std::string tag, int trucks, std::FILE* log);
  ~Netns();
  Netns(const Netns&) = delete;
  Netns& operator=(const Netns&) = delete;

  // Deletes the namespaces and veth pairs named cvl<pid>-... / cvl<pid>[th]<i> whose
  // launcher pid no longer runs convoy-launch (or is this process, which has made none
  // yet). Says which on stderr and in `log`; returns how many namespaces went.
  static int remove_stale(std::FILE* log);

  [[nodiscard]] std::string namespace_of(int truck) const;
  // Takes truck i's link up or down; false if `ip` failed.
  bool set_link(int truck, bool up);
  // Moves the calling thread into truck i's namespace (0: the launcher's).
  void enter(int truck) const;

 private:
  void build(int trucks);
  void teardown();
  [[nodiscard]] std::string veth_of(int truck) const;

  std::string tag_, hub_;
  std::FILE* log_;
  std::vector<std::string> made_, veths_;
};

}  // namespace convoy::launch
