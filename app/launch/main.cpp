// convoy-launch: a real multi-process convoy on one machine.
//
//   convoy-launch --trucks L --scenario FILE --duration SECONDS [--netns]
//                 [--kill I@T]... [--cut I@T1-T2]... [--truck-env I:NAME=VALUE]... [--json]
//
// Starts L `convoyd --hal mock` processes (one per truck, each simulating its own
// vehicle), sends truck 1 the leader command (the scenario's target speed), and checks
// the convoy from the trucks' sim-truth topic: gaps, e_m1, e_m2, collisions. On loopback
// each run has a DDS domain id of its own; with --netns every truck runs in a network
// namespace of its own, joined by veth pairs to a bridge in a hub namespace, so the
// trucks talk real UDP to each other. Everything started is stopped, whatever happens.
//
// The rooms: options (flags, faults), session (one run), netns, trucks (the convoyd
// processes), checker (sim truth, and the only door to the simulated world), report.
#include "options.hpp"
#include "session.hpp"

int main(int argc, char** argv) {
  const auto command_line = convoy::launch::parse_command_line(argc, argv);
  if (command_line.exit_code) return *command_line.exit_code;
  return convoy::launch::run_launch(command_line.options);
}
