#pragma once
// The only door to Cyclone DDS (C API). Nothing outside comms/ includes a DDS header.
//
// Topics: "convoy_state" (NeighbourState, every truck writes its own instance),
// "convoy_clock" (ClockExchange, between neighbours: the two-way time stamps),
// "convoy_leader_command" (LeaderCommand, the station writes, truck 1 reads),
// "convoy_sim_truth" (SimTruth, mock-HAL trucks write, the launcher's checker reads).
// QoS for the state stream: best effort, KEEP_LAST 1, a deadline, automatic liveliness
// with a lease. Partitions keep two convoys on one network apart: "convoy-<id>" for
// commands and truth, "convoy-<id>.truck-<i>" for truck i's states (its neighbours and
// the observers read it). Init-time construction throws CommsError; the per-period calls
// return status and never throw.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "convoy/comms/clock_sync.hpp"
#include "convoy/comms/neighbour_table.hpp"

namespace convoy::comms {

// What is wrong with a Cyclone XML file given on a command line, or "" if nothing: it must
// be a readable, non-empty regular file. Cyclone itself takes a directory or an empty
// file silently and falls back to its defaults (the external interface and multicast,
// not loopback).
[[nodiscard]] std::string dds_config_problem(const std::string& path);


class CommsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Called on Cyclone's receive thread as soon as neighbour states arrive (event-driven:
// a polling reader would add up to a period of latency). Must not block.
using StateHandler = void (*)(void* ctx, const WireState* states, int n, std::int64_t recv_mono_ns,
                              std::int64_t recv_real_ns);

struct LinkConfig {
  std::uint32_t domain = 0;
  std::string config_uri;        // Cyclone XML: "file:///..." or inline XML; empty = Cyclone's default
  std::uint32_t convoy_id = 1;
  int self = 1;                  // our index (1-based); 0 = an observer (station, checker)
  int convoy_size = 0;           // trucks in the convoy; 0 = unknown (then truck self+1 is read too)
  double deadline_s = 0.06;      // DDS deadline on the state stream [s]
  double lease_s = 0.5;          // liveliness lease [s]
  bool write_state = true;
  bool read_state = true;
  bool write_truth = false;
  bool read_truth = false;
  bool read_leader_command = false;
  bool write_leader_command = false;
  StateHandler on_states = nullptr;  // set: states are pushed to it; unset: take_states()
  void* on_states_ctx = nullptr;
  // Trucks (self >= 1 that read and write states) estimate their neighbours' clocks
  // (request_clocks(), clock()); replies to the neighbours' requests are automatic.
  bool clock_sync = true;
  ClockLimits clock_limits;
  // DDS Security: a directory made by toolchain/convoy-keys for this participant's
  // identity (truck-<k>, station, observer: key.pem, cert.pem, identity_ca.pem,
  // permissions_ca.pem, governance.p7s, permissions.p7s). Empty: no DDS Security.
  std::string security_dir;
};

// What is wrong with a DDS Security directory, or "" if nothing (every file present and
// readable, the private key not readable by others).
[[nodiscard]] std::string security_dir_problem(const std::string& dir);

struct TruthState {
  std::uint8_t truck = 0;
  std::uint32_t convoy_id = 0;
  std::int64_t sample_time_ns = 0;
  double px = 0, py = 0, yaw = 0, speed = 0, steer = 0;
  std::uint8_t mode = 0;
};

struct LeaderCmd {
  std::uint32_t convoy_id = 0;
  std::uint32_t seq = 0;
  std::int64_t sample_time_ns = 0;
  std::uint8_t kind = 0;  // 0 target speed (+ waypoints), 1 joystick
  double target_speed = 0.0;
  double steer = 0.0;
  std::vector<std::pair<double, double>> waypoints;  // mission frame [m]
};

// Events the DDS listeners report, per truck index (1..kMaxTrucks).
inline constexpr int kMaxTrucks = 64;
struct LinkEvents {
  std::array<std::atomic<std::int64_t>, kMaxTrucks + 1> deadline_missed_ns{};  // CLOCK_MONOTONIC of the last miss
  std::array<std::atomic<std::uint32_t>, kMaxTrucks + 1> deadline_missed{};
  std::array<std::atomic<std::int64_t>, kMaxTrucks + 1> liveliness_lost_ns{};
  std::array<std::atomic<std::uint32_t>, kMaxTrucks + 1> liveliness_lost{};
  // Clock exchanges refused: another convoy, a writer speaking for another truck than
  // its partition's, not addressed to us, or a reply to no request of ours (a replay).
  std::atomic<std::uint64_t> clock_rejected{0};
  std::atomic<std::uint64_t> clock_ignored{0};  // between two other trucks, heard in a neighbour's partition
  std::atomic<std::uint64_t> clock_replies_sent{0};
};

// A neighbour's clock as reported (not used to control).
struct ClockReport {
  ClockView view;
  std::uint64_t exchanges = 0, slow = 0, outliers = 0, resets = 0;
  // Its CLOCK_REALTIME minus ours, from its last reply: what a wall-clock step looks
  // like from here. Diagnostic only: ages come from `view`.
  std::int64_t wall_offset_ns = 0;
  bool wall_offset_known = false;
};

class DdsLink {
 public:
  explicit DdsLink(const LinkConfig& c);
  ~DdsLink();
  DdsLink(const DdsLink&) = delete;
  DdsLink& operator=(const DdsLink&) = delete;

  [[nodiscard]] bool publish(const WireState& s);
  [[nodiscard]] bool publish(const TruthState& s);
  [[nodiscard]] bool publish(const LeaderCmd& c);

  // Takes up to `max` new samples into `out`; returns how many (no allocation for the
  // fixed-size types).
  int take_states(WireState* out, int max);
  int take_truth(TruthState* out, int max);
  // The newest leader command, if one arrived.
  bool take_leader_command(LeaderCmd& out);

  [[nodiscard]] const LinkEvents& events() const;
  [[nodiscard]] std::uint64_t write_errors() const;

  // The wire clock is our CLOCK_MONOTONIC plus this offset (the wall clock at mission
  // start minus the monotonic clock then): publish times and clock replies are on it.
  void set_wire_clock(std::int64_t offset_ns);
  // Sends a clock request to each neighbour (the comms task, a few times a second).
  void request_clocks();
  // The estimate of truck k's wire clock against our CLOCK_MONOTONIC, as of now_mono_ns.
  [[nodiscard]] ClockView clock(int truck, std::int64_t now_mono_ns) const;
  [[nodiscard]] ClockReport clock_report(int truck, std::int64_t now_mono_ns) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace convoy::comms
