#pragma once
// One truck's runtime configuration for convoyd (config/truck.yaml): who the truck is in
// the convoy, the failsafe limits, and which controller parameter file it runs with.
// Same rules as the controller file: one schema (truck_config.cpp), every key required,
// errors name the file, the line, the key and the allowed range.
#include <span>
#include <string>

#include "convoy/config/controller_config.hpp"

namespace convoy::config {

struct RuntimeParams {
  int truck_index = 1;   // 1 = the first truck (the leader)
  int convoy_size = 1;   // trucks in the convoy
  int stall_missed_deadlines = 3;  // N: control deadlines missed in a row that trip the guard
  double stall_ms = 100.0;         // T: control stall that trips the guard [ms]
  double ego_timeout_s = 0.1;      // odometry older than this latches SAFE_STOP [s]
  double neighbour_timeout_s = 0.5;  // neighbour reports older than this are lost [s]
  double init_timeout_s = 5.0;     // no odometry this long after start is a FAULT [s]
  int fallbacks_to_stop = 25;      // consecutive fallback periods that latch SAFE_STOP
  double stop_decel = 3.0;         // controlled stop deceleration [m/s^2]
  // Degrade, don't stop (stack::TruckParams): a lost neighbour leaves the truck driving on
  // for degrade_s at degrade_speed_factor of v_t, degrade_time_gap_s behind what is ahead.
  double degrade_s = 10.0;             // [s]
  double degrade_speed_factor = 0.5;   // [-]
  double degrade_time_gap_s = 1.0;     // [s]
  double shutdown_stop_s = 0.2;    // on SIGINT/SIGTERM, stop commands are sent this long [s]
  int dds_receive_priority = 55;   // SCHED_FIFO priority of Cyclone's receive thread; 0: SCHED_OTHER
  // Neighbour clocks (comms/clock_sync.hpp): a neighbour whose offset is known less well
  // than clock_max_error_s, or that moved by clock_jump_s, is not heard until it is again.
  double clock_max_rtt_s = 0.05;    // a clock exchange with a longer round trip is not used [s]
  double clock_max_error_s = 0.01;  // the offset's bound above this: not usable [s]
  double clock_jump_s = 0.02;       // an exchange this far from the estimate: the clock moved [s]
};

// The VESC motor controller, the drive train and the steering servo (config/truck.yaml,
// vesc.*): what turns a speed into ERPM and an angle into a servo position.
// Defaults are config/truck.yaml's (test_truck_config checks it).
struct VescParams {
  int id = 5;                  // the VESC's CAN id
  int sender_id = 10;          // ours, in buffer packets
  double gear_ratio = 9.8;     // motor turns per wheel turn
  double wheel_radius_m = 0.054;
  int motor_pole_pairs = 2;
  double servo_center = 0.5;   // servo position straight ahead [0, 1]
  double servo_per_rad = -0.9; // servo position per radian of steering, positive left
  double servo_min = 0.1;      // the linkage's limits [0, 1]
  double servo_max = 0.9;
  double status_timeout_ms = 100.0;  // no STATUS this long: the link is lost
  // The VESC's own timeout (APPCONF_TIMEOUT_MSEC, set in VESC Tool; the firmware's
  // default is 1000): no command this long and it brakes the motor (with the timeout
  // brake current set). The simulated VESC and convoy-launch's checker run on it.
  double command_timeout_ms = 100.0;
  bool operator==(const VescParams&) const = default;
};

// Where the real truck's devices are (config/truck.yaml, devices.*): the names a backend
// opens at configure time.
struct DeviceParams {
  std::string can_interface = "can0";       // SocketCAN interface of the VESC
  std::string imu_device = "/dev/ttyACM0";  // the IMU's serial port (MIP)
  int imu_baud = 115200;
  int odometry_domain = 0;                  // the estimator's ROS_DOMAIN_ID
  std::string odometry_topic = "odom";      // ROS 2 topic of the estimator (rt/<topic> on DDS)
  std::string odometry_frame = "map";       // its header.frame_id
  std::string odometry_child_frame = "base_link";  // its child_frame_id
  bool operator==(const DeviceParams&) const = default;
};

// The LiDAR (config/truck.yaml, lidar.*): a Velodyne VLP-16 and where it sits. The mock
// HAL simulates the same sensor at the same place and sends its packets to the driver.
struct LidarParams {
  std::string address = "0.0.0.0";  // where the driver listens for the data packets (IPv4)
  int port = 2368;                  // the VLP-16's data port (the mock HAL ignores it: 127.0.0.1, a port the kernel picks)
  double mount_x_m = 0.20;          // optical centre ahead of the rear axle [m]
  double mount_y_m = 0.0;           // ...to the left [m]
  double mount_z_m = 0.25;          // ...above the ground [m]
  double mount_yaw_deg = 0.0;       // the sensor's forward axis against the truck's heading [deg]
  double min_range_m = 0.4;         // nearer returns are dropped (the VLP-16's blind zone) [m]
  double max_range_m = 100.0;       // farther returns are dropped [m]
  bool operator==(const LidarParams&) const = default;
};

// Perception (config/truck.yaml, perception.*; perception/README.md): the masks toward the
// neighbours, the obstacle grid and the LiDAR check of the neighbours' claims.
// The obstacle grid's most cells per side (perception::kGridMaxCells; app/convoyd holds the
// two equal, config knowing nothing of perception).
inline constexpr int kGridMaxCellsPerSide = 256;

struct PerceptionParams {
  bool enabled = true;
  double truck_length_m = 0.57;        // the neighbours' footprint (the Traxxas trucks) [m]
  double truck_width_m = 0.30;         // [m]
  double truck_height_m = 0.30;        // body and LiDAR above the ground [m]
  double mask_margin_m = 0.10;         // grown on each side of a neighbour's predicted footprint [m]
  bool mask_shadow = true;             // also remove the sector a neighbour shadows
  double grid_size_m = 20.0;           // the obstacle grid's side, truck-centred [m]
  double grid_cell_m = 0.1;            // its cell [m]; grid_size_m / grid_cell_m at most 256
  double obstacle_min_height_m = 0.10;  // returns below this are the floor [m]
  double obstacle_max_height_m = 1.5;  // returns above this are overhead [m]
  double check_range_m = 20.0;         // neighbours farther than this are not checked [m]
  int untrust_after_scans = 3;         // N: scans in a row that do not see a neighbour where it says it is
  int trust_after_scans = 5;           // M: scans in a row that see it again
  std::string cloud_topic = "convoy/points_masked";  // ROS 2 topic of the masked cloud (domain: devices.odometry_domain)
  bool operator==(const PerceptionParams&) const = default;
};

// The field log convoyd writes (app/fieldlog).
struct LogParams {
  double rotate_mb = 256.0;  // a new file once the current one is this large [MiB]; 0: never
  double rotate_s = 3600.0;  // ...or after this long [s]; 0: never
  double sync_s = 1.0;       // fdatasync at least this often [s]: what a power cut may lose
  double dir_max_mb = 8192.0;  // --log-dir: oldest logs deleted at start down to this [MiB]
  bool operator==(const LogParams&) const = default;
};

struct TruckConfig {
  std::string source;           // the file read
  std::string controller_file;  // resolved path of the controller parameter file
  std::string hal;              // the HAL backend by name (hal::make_backend)
  std::string hal_where;        // file:line of the `hal` key, for errors about its value
  RuntimeParams runtime;
  VescParams vesc;
  DeviceParams devices;
  LidarParams lidar;
  PerceptionParams perception;
  LogParams log;
  control::ControllerParams controller;
};

[[nodiscard]] std::span<const BasicParamSpec<TruckConfig>> truck_schema();

// Reads the truck file and the controller file it names (relative to the truck file).
[[nodiscard]] TruckConfig load_truck_config(const std::string& path);
// `controller_text`: the controller file's text, read instead of the file the truck file
// names (convoy-log replay: the files as the log recorded them).
[[nodiscard]] TruckConfig parse_truck_config(const std::string& text, const std::string& source,
                                             const std::string* controller_text = nullptr);

}  // namespace convoy::config
