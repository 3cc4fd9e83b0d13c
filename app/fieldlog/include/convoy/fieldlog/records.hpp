#pragma once
// THE FIELD LOG'S RECORDS, defined once. Every record type is a plain struct with one
// `visit` listing its fields in order, each with its name, unit and meaning. From that one
// list come the ros2msg schema text written into the file (cdr.hpp: schema_text), the CDR
// encoder convoyd's logger task uses, the decoder convoy-log reads with, and the CSV
// columns of `convoy-log export`. Add a field in one place and all four follow.
//
// The real-time tasks never encode: they push these structs (the fixed-size ones) into
// SPSC rings by copy; the logger task encodes and writes (app/convoyd/logger_task.cpp).
//
// Units: [s] seconds, [ns] nanoseconds, [m], [rad], [m/s], [m/s^2], [us] microseconds,
// [-] a count, an index or a flag.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace convoy::fieldlog {

// How many of the plan's first states each period records (of the horizon's 41).
inline constexpr int kPlanStates = 10;
// The tasks of convoyd's schedule, in TaskId order (app/convoyd/schedule.hpp checks it).
inline constexpr int kLogTasks = 8;
// comms::Reject's reasons (comms/neighbour_table.hpp checks it).
inline constexpr int kLogRejectReasons = 19;

// A neighbour as the control task handed it to the truck this period (stack::NeighbourInput).
struct NeighbourIn {
  bool heard = false;  // a sample has been accepted at all
  double t_sample = 0, px = 0, py = 0, yaw = 0, v = 0, steer = 0, accel = 0, path_s = 0, target_speed = 0;
  std::uint8_t mode = 0;
  std::uint32_t faults = 0, mission_seq = 0;
  std::int64_t received_ns = 0;
  bool link_lost = false, untrusted = false;
  double age_s = 0;  // derived: t - t_sample, for the reader; replay does not use it

  template <class V>
  void visit(V& f) {
    f("heard", heard, "-", "1 once a sample of this neighbour has been accepted");
    f("t_sample", t_sample, "s", "when it sampled its state, in our mission clock");
    f("px", px, "m", "rear axle, world frame");
    f("py", py, "m", "rear axle, world frame");
    f("yaw", yaw, "rad", "heading, continuous");
    f("v", v, "m/s", "forward speed");
    f("steer", steer, "rad", "measured steering angle");
    f("accel", accel, "m/s^2", "commanded acceleration");
    f("path_s", path_s, "m", "arc length on its path");
    f("target_speed", target_speed, "m/s", "the v_t it drives for");
    f("mode", mode, "-", "its RunMode");
    f("faults", faults, "-", "its fault bits");
    f("mission_seq", mission_seq, "-", "the station's mission it drives");
    f("received_ns", received_ns, "ns", "arrival, our mission clock");
    f("link_lost", link_lost, "-", "the transport reported a missed deadline or lost liveliness since");
    f("untrusted", untrusted, "-", "our LiDAR does not see it where it says it is");
    f("age_s", age_s, "s", "t - t_sample at this period");
  }
};

// One control period: everything the truck step was given and everything it decided.
// `convoy-log replay` rebuilds stack::TruckInputs from the inputs alone.
struct Period {
  static constexpr const char* kTopic = "/convoy/period";
  static constexpr const char* kSchema = "convoy_msgs/msg/Period";

  double t = 0;                    // mission clock of this activation
  std::int64_t t_real_ns = 0;      // CLOCK_REALTIME of the activation
  std::uint64_t period = 0;        // activations since start
  // --- inputs
  bool ego_have = false;
  double odom_t = 0, odom_px = 0, odom_py = 0, odom_yaw = 0, odom_v = 0;
  std::uint32_t odom_faults = 0;
  double speed_measured = 0, steer_measured = 0;
  std::uint32_t hal_faults = 0;
  NeighbourIn lead, follow;
  bool cmd_heard = false;
  std::uint8_t cmd_kind = 0;
  double cmd_target_speed = 0, cmd_steer = 0, cmd_received_t = 0;
  bool mission_taken = false;
  std::uint32_t mission_seq = 0;
  double mission_target_speed = 0;
  bool guard_tripped = false, stop_request = false, reset_request = false, impostor = false;
  bool grid_used = false;      // an obstacle grid was handed to the truck...
  std::uint64_t grid_seq = 0;  // ...this one (Grid record)
  // --- outputs
  double cmd_speed = 0, cmd_steer_out = 0;
  std::uint8_t mode = 0, previous = 0, reason = 0;
  bool mode_changed = false;
  bool lead_fresh = false, follow_fresh = false, lead_trusted = true, follow_trusted = true;
  double target_speed = 0;
  std::uint8_t stack_mode = 0, solve_status = 0;
  std::int32_t iterations = 0;
  double ego_s = 0, d_ref_lead = 0, accel = 0;
  bool lead_used = false, follow_used = false;
  bool planner_checked = false, planner_blocked = false, planner_active = false, planner_creeping = false,
       planner_path_found = false;
  std::int32_t planner_path = -1, planner_free_paths = 0;
  double planner_free_length = 0, planner_target_heading = 0, planner_speed = 0;
  std::uint8_t planner_status = 0;
  std::int32_t plan_n = 0;
  std::array<double, kPlanStates> plan_px{}, plan_py{}, plan_yaw{}, plan_v{};
  std::int64_t step_ns = 0, exec_ns = 0;

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "mission clock of this control activation");
    f("t_real_ns", t_real_ns, "ns", "CLOCK_REALTIME as the activation started: aligns the trucks' logs");
    f("period", period, "-", "control activations since the start");
    f("ego_have", ego_have, "-", "an odometry sample has arrived at all");
    f("odom_t", odom_t, "s", "odometry sample time, mission clock");
    f("odom_px", odom_px, "m", "rear axle, world frame");
    f("odom_py", odom_py, "m", "rear axle, world frame");
    f("odom_yaw", odom_yaw, "rad", "heading, continuous");
    f("odom_v", odom_v, "m/s", "forward speed of the estimate");
    f("odom_faults", odom_faults, "-", "the estimate's fault bits (pose jump)");
    f("speed_measured", speed_measured, "m/s", "motor controller's wheel speed");
    f("steer_measured", steer_measured, "rad", "servo angle");
    f("hal_faults", hal_faults, "-", "motor controller's and servo's fault bits");
    f.group("lead", lead);
    f.group("follow", follow);
    f("cmd_heard", cmd_heard, "-", "truck 1: the station has been heard");
    f("cmd_kind", cmd_kind, "-", "station command: 0 speed, 1 joystick");
    f("cmd_target_speed", cmd_target_speed, "m/s", "station's target speed, within our limits");
    f("cmd_steer", cmd_steer, "rad", "station's joystick steering");
    f("cmd_received_t", cmd_received_t, "s", "when the station's command arrived, mission clock");
    f("mission_taken", mission_taken, "-", "a new mission from the station was handed over this period");
    f("mission_seq", mission_seq, "-", "...its station sequence number (Mission record)");
    f("mission_target_speed", mission_target_speed, "m/s", "the configured mission's v_t at t");
    f("guard_tripped", guard_tripped, "-", "the stall guard has latched");
    f("stop_request", stop_request, "-", "the process is stopping");
    f("reset_request", reset_request, "-", "the operator asks to leave SAFE_STOP");
    f("impostor", impostor, "-", "another sender published as this truck (own_index) within the last second");
    f("grid_used", grid_used, "-", "an obstacle grid was handed to the truck (none: absent, invalid or too old)");
    f("grid_seq", grid_seq, "-", "...its scan's sequence number (Grid record)");
    f("cmd_speed", cmd_speed, "m/s", "actuator command: speed setpoint");
    f("cmd_steer_out", cmd_steer_out, "rad", "actuator command: steering angle");
    f("mode", mode, "-", "RunMode after this period");
    f("previous", previous, "-", "RunMode before this period");
    f("reason", reason, "-", "ModeReason of the last transition");
    f("mode_changed", mode_changed, "-", "the mode changed this period");
    f("lead_fresh", lead_fresh, "-", "the lead counts as fresh");
    f("follow_fresh", follow_fresh, "-", "the follower counts as fresh");
    f("lead_trusted", lead_trusted, "-", "the LiDAR check trusts the lead");
    f("follow_trusted", follow_trusted, "-", "the LiDAR check trusts the follower");
    f("target_speed", target_speed, "m/s", "v_t this period");
    f("stack_mode", stack_mode, "-", "controller mode: 0 convoy, 1 fallback, ...");
    f("solve_status", solve_status, "-", "iLQR status: 0 converged, 1 iteration limit, 2 invalid input, 3 numerical failure");
    f("iterations", iterations, "-", "iLQR iterations this period");
    f("ego_s", ego_s, "m", "arc length on this truck's path");
    f("d_ref_lead", d_ref_lead, "m", "desired gap to the lead; 0 without one");
    f("accel", accel, "m/s^2", "commanded acceleration");
    f("lead_used", lead_used, "-", "the lead's state entered the cost");
    f("follow_used", follow_used, "-", "the follower's state entered the cost");
    f("planner_checked", planner_checked, "-", "the convoy trajectory was checked against a grid");
    f("planner_blocked", planner_blocked, "-", "...and touched an occupied cell");
    f("planner_active", planner_active, "-", "the local planner drove");
    f("planner_creeping", planner_creeping, "-", "standing and stuck: creeping along a path free with the body alone");
    f("planner_path_found", planner_path_found, "-", "a path free for the stopping distance was chosen");
    f("planner_path", planner_path, "-", "its index in the path set; -1: none");
    f("planner_free_paths", planner_free_paths, "-", "paths free over their whole length");
    f("planner_free_length", planner_free_length, "m", "the chosen path's free start");
    f("planner_target_heading", planner_target_heading, "rad", "theta_T in the truck frame");
    f("planner_speed", planner_speed, "m/s", "v_T");
    f("planner_status", planner_status, "-", "the path follower's iLQR status");
    f("plan_n", plan_n, "-", "states in the plan (the first kPlanStates are recorded)");
    f("plan_px", plan_px, "m", "the plan's first states: x");
    f("plan_py", plan_py, "m", "the plan's first states: y");
    f("plan_yaw", plan_yaw, "rad", "the plan's first states: heading");
    f("plan_v", plan_v, "m/s", "the plan's first states: speed");
    f("step_ns", step_ns, "ns", "the truck step's time (the solve and everything around it)");
    f("exec_ns", exec_ns, "ns", "release to record: the control activation so far");
  }
};

// A mode change, with names (written by the logger from the Period that made it).
struct ModeChange {
  static constexpr const char* kTopic = "/convoy/mode";
  static constexpr const char* kSchema = "convoy_msgs/msg/ModeChange";
  double t = 0;
  std::int64_t t_real_ns = 0;
  std::uint8_t from = 0, to = 0, reason = 0;
  std::string from_name, to_name, reason_name;

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "mission clock");
    f("t_real_ns", t_real_ns, "ns", "CLOCK_REALTIME");
    f("from", from, "-", "RunMode before");
    f("to", to, "-", "RunMode after");
    f("reason", reason, "-", "ModeReason");
    f("from_name", from_name, "-", "RunMode before, by name");
    f("to_name", to_name, "-", "RunMode after, by name");
    f("reason_name", reason_name, "-", "ModeReason, by name");
  }
};

// One neighbour sample as the DDS receive thread offered it to the neighbour table.
struct NeighbourRx {
  static constexpr const char* kTopic = "/convoy/neighbour_rx";
  static constexpr const char* kSchema = "convoy_msgs/msg/NeighbourRx";
  double t = 0;                // arrival, mission clock
  std::int64_t t_real_ns = 0;  // arrival, CLOCK_REALTIME
  std::uint8_t truck = 0;
  std::uint32_t convoy_id = 0, seq = 0;
  std::uint8_t verdict = 0;  // 0 accepted, 1 rejected, 2 not a neighbour
  std::uint8_t reason = 255;  // comms::Reject when rejected
  double sample_age_s = 0, latency_s = 0;
  double px = 0, py = 0, yaw = 0, speed = 0, steer = 0, accel = 0, path_s = 0, target_speed = 0;
  std::uint8_t mode = 0;
  std::uint32_t faults = 0, mission_seq = 0;

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "arrival, mission clock");
    f("t_real_ns", t_real_ns, "ns", "arrival, CLOCK_REALTIME");
    f("truck", truck, "-", "the sender's index");
    f("convoy_id", convoy_id, "-", "the sender's convoy");
    f("seq", seq, "-", "the sender's sequence number");
    f("verdict", verdict, "-", "0 accepted, 1 rejected, 2 not a neighbour of ours");
    f("reason", reason, "-", "comms::Reject when rejected, 255 otherwise");
    f("sample_age_s", sample_age_s, "s", "our wall clock at arrival minus the sender's sample time");
    f("latency_s", latency_s, "s", "our wall clock at arrival minus the sender's publish time");
    f("px", px, "m", "as sent");
    f("py", py, "m", "as sent");
    f("yaw", yaw, "rad", "as sent");
    f("speed", speed, "m/s", "as sent");
    f("steer", steer, "rad", "as sent");
    f("accel", accel, "m/s^2", "as sent");
    f("path_s", path_s, "m", "as sent");
    f("target_speed", target_speed, "m/s", "as sent");
    f("mode", mode, "-", "as sent");
    f("faults", faults, "-", "as sent");
    f("mission_seq", mission_seq, "-", "as sent");
  }
};

// A command from the station as the comms task took it (truck 1).
struct StationCommand {
  static constexpr const char* kTopic = "/convoy/station";
  static constexpr const char* kSchema = "convoy_msgs/msg/StationCommand";
  double t = 0;
  std::int64_t t_real_ns = 0;
  std::uint32_t seq = 0, convoy_id = 0;
  std::uint8_t kind = 0;
  double target_speed = 0, steer = 0;
  std::uint32_t waypoints = 0;
  std::uint8_t verdict = 0;  // 0 accepted, 2 refused (1, clamped, was an earlier build's)

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "taken, mission clock");
    f("t_real_ns", t_real_ns, "ns", "taken, CLOCK_REALTIME");
    f("seq", seq, "-", "the station's sequence number");
    f("convoy_id", convoy_id, "-", "as sent");
    f("kind", kind, "-", "0 speed, 1 joystick");
    f("target_speed", target_speed, "m/s", "as sent");
    f("steer", steer, "rad", "as sent");
    f("waypoints", waypoints, "-", "waypoints carried (a mission when 2 or more)");
    f("verdict", verdict, "-", "0 accepted, 2 refused (leader_command_rejections says why); 1 (clamped) is no longer sent");
  }
};

// A mission from the station: its waypoints, and whether a path was built from them.
inline constexpr int kMaxMissionWaypoints = 512;
struct Mission {
  static constexpr const char* kTopic = "/convoy/mission";
  static constexpr const char* kSchema = "convoy_msgs/msg/Mission";
  double t = 0;
  std::uint32_t seq = 0;
  bool accepted = false;
  std::vector<double> x, y;

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "offered to control, mission clock");
    f("seq", seq, "-", "the station's command that carried it");
    f("accepted", accepted, "-", "a usable path was built and handed to control");
    f("x", x, "m", "waypoints, world frame");
    f("y", y, "m", "waypoints, world frame");
  }
};

// An obstacle grid as perception published it to control: its pose and layout and its
// non-empty cells (index iy * cells_x + ix, return count).
struct Grid {
  static constexpr const char* kTopic = "/convoy/grid";
  static constexpr const char* kSchema = "convoy_msgs/msg/Grid";
  std::uint64_t seq = 0;
  double t = 0;
  std::int64_t stamp_ns = 0;
  double px = 0, py = 0, yaw = 0;
  std::int32_t cells_x = 0, cells_y = 0;
  double resolution = 0;
  std::uint8_t min_points = 1;
  std::uint32_t occupied = 0;
  std::vector<std::uint32_t> cell;
  std::vector<std::uint8_t> count;

  template <class V>
  void visit(V& f) {
    f("seq", seq, "-", "the scan's sequence number");
    f("t", t, "s", "the scan's mission time");
    f("stamp_ns", stamp_ns, "ns", "CLOCK_MONOTONIC of the scan's first firing");
    f("px", px, "m", "world position of the grid frame's origin (ego rear axle)");
    f("py", py, "m", "world position of the grid frame's origin");
    f("yaw", yaw, "rad", "world heading of the grid frame's x axis");
    f("cells_x", cells_x, "-", "cells along x");
    f("cells_y", cells_y, "-", "cells along y");
    f("resolution", resolution, "m", "cell side");
    f("min_points", min_points, "-", "returns that make a cell occupied");
    f("occupied", occupied, "-", "cells with at least min_points returns");
    f("cell", cell, "-", "non-empty cells: iy * cells_x + ix");
    f("count", count, "-", "their return counts");
  }
};

// convoyd's profiler, once a second: per task of the schedule (order in `tasks`).
struct Profile {
  static constexpr const char* kTopic = "/convoy/profile";
  static constexpr const char* kSchema = "convoy_msgs/msg/Profile";
  double t = 0;
  std::int64_t t_real_ns = 0;
  std::string tasks;  // comma-separated names
  std::array<std::uint64_t, kLogTasks> activations{}, missed_deadlines{}, allocations{};
  std::array<double, kLogTasks> wake_p99_us{}, wake_max_us{}, exec_p50_us{}, exec_p99_us{}, exec_max_us{};

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "mission clock");
    f("t_real_ns", t_real_ns, "ns", "CLOCK_REALTIME");
    f("tasks", tasks, "-", "the tasks, comma-separated, in the order of the arrays");
    f("activations", activations, "-", "since start");
    f("missed_deadlines", missed_deadlines, "-", "since start");
    f("allocations", allocations, "-", "heap allocations after init");
    f("wake_p99_us", wake_p99_us, "us", "release to running, 99th percentile since start");
    f("wake_max_us", wake_max_us, "us", "release to running, largest since start");
    f("exec_p50_us", exec_p50_us, "us", "run time, median since start");
    f("exec_p99_us", exec_p99_us, "us", "run time, 99th percentile since start");
    f("exec_max_us", exec_max_us, "us", "run time, largest since start");
  }
};

// Every rejection and fault counter, written whenever one of them changed.
struct Counters {
  static constexpr const char* kTopic = "/convoy/counters";
  static constexpr const char* kSchema = "convoy_msgs/msg/Counters";
  double t = 0;
  std::int64_t t_real_ns = 0;
  std::uint64_t hal_send_errors = 0, nonfinite_at_hal = 0, shutdown_stops = 0, seqlock_misses = 0;
  std::uint64_t missions_received = 0, missions_rejected = 0, leader_commands_rejected = 0,
                leader_commands_clamped = 0;
  std::array<std::uint64_t, kLogRejectReasons> neighbour_rejected{};
  std::uint64_t neighbour_not_ours = 0;
  std::uint64_t scans = 0, lidar_non_finite = 0, lidar_overflow = 0, scan_invalid_input = 0, imu_stale = 0,
                trust_stale = 0, grid_stale = 0;
  std::uint64_t lead_disagrees = 0, follow_disagrees = 0;
  std::uint8_t guard_trip = 0;
  std::uint64_t log_dropped = 0;  // records the real-time tasks could not hand to the logger

  bool operator==(const Counters&) const = default;

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "mission clock");
    f("t_real_ns", t_real_ns, "ns", "CLOCK_REALTIME");
    f("hal_send_errors", hal_send_errors, "-", "commands the HAL failed to send");
    f("nonfinite_at_hal", nonfinite_at_hal, "-", "non-finite commands refused at the HAL");
    f("shutdown_stops", shutdown_stops, "-", "stop commands sent while shutting down");
    f("seqlock_misses", seqlock_misses, "-", "control periods without a consistent ego copy");
    f("missions_received", missions_received, "-", "station missions accepted");
    f("missions_rejected", missions_rejected, "-", "station missions refused");
    f("leader_commands_rejected", leader_commands_rejected, "-", "station commands refused");
    f("leader_commands_clamped", leader_commands_clamped, "-", "station commands clamped to our limits");
    f("neighbour_rejected", neighbour_rejected, "-", "neighbour samples refused, by comms::Reject");
    f("neighbour_not_ours", neighbour_not_ours, "-", "samples of trucks that are not our neighbours");
    f("scans", scans, "-", "LiDAR revolutions processed");
    f("lidar_non_finite", lidar_non_finite, "-", "non-finite LiDAR points dropped");
    f("lidar_overflow", lidar_overflow, "-", "LiDAR points beyond the cloud's capacity");
    f("scan_invalid_input", scan_invalid_input, "-", "scans not placed: bad pose or times");
    f("imu_stale", imu_stale, "-", "scans placed without the gyro");
    f("trust_stale", trust_stale, "-", "control periods whose LiDAR verdict was too old");
    f("grid_stale", grid_stale, "-", "control periods whose newest grid was too old");
    f("lead_disagrees", lead_disagrees, "-", "scans where the LiDAR did not see the lead where it said");
    f("follow_disagrees", follow_disagrees, "-", "...the follower");
    f("guard_trip", guard_trip, "-", "the stall guard's latched trip (0: none)");
    f("log_dropped", log_dropped, "-", "records the real-time tasks could not hand to the logger (full rings)");
  }
};

// A CAN frame on the motor controller's bus, as the HAL sent or received it.
struct CanFrame {
  static constexpr const char* kTopic = "/convoy/can";
  static constexpr const char* kSchema = "convoy_msgs/msg/CanFrame";
  double t = 0;
  std::uint32_t id = 0;  // with the EFF flag as SocketCAN gives it
  std::uint8_t dlc = 0;
  std::uint8_t rx = 0;   // 1 received, 0 sent
  std::array<std::uint8_t, 8> data{};

  template <class V>
  void visit(V& f) {
    f("t", t, "s", "mission clock");
    f("id", id, "-", "CAN id with SocketCAN's flag bits (bit 31: extended frame)");
    f("dlc", dlc, "-", "data length");
    f("rx", rx, "-", "1 received, 0 sent");
    f("data", data, "-", "payload bytes");
  }
};

}  // namespace convoy::fieldlog
