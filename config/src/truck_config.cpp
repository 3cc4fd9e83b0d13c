#include "convoy/config/truck_config.hpp"

#include <cmath>
#include <filesystem>

#include "convoy/config/yaml_reader.hpp"
#include "schema_reader.hpp"

namespace convoy::config {
namespace {

using R = TruckConfig;

const BasicParamSpec<R> kTruckSchema[] = {
    {"truck.index", 1, true, 1, 64, "-", "this truck's place in the convoy, 1 = first (the leader)",
     [](R& p, const double* v) { p.runtime.truck_index = static_cast<int>(v[0]); }},
    {"truck.convoy_size", 1, true, 1, 64, "-", "number of trucks in the convoy",
     [](R& p, const double* v) { p.runtime.convoy_size = static_cast<int>(v[0]); }},
    {"runtime.stall_missed_deadlines", 1, true, 1, 50, "-",
     "N: control deadlines missed in a row that make the stall guard stop the truck",
     [](R& p, const double* v) { p.runtime.stall_missed_deadlines = static_cast<int>(v[0]); }},
    {"runtime.stall_ms", 1, false, 10, 2000, "ms",
     "T: time without a completed control period that makes the stall guard stop the truck",
     [](R& p, const double* v) { p.runtime.stall_ms = v[0]; }},
    {"runtime.ego_timeout_s", 1, false, 0.01, 2.0, "s", "odometry older than this latches SAFE_STOP",
     [](R& p, const double* v) { p.runtime.ego_timeout_s = v[0]; }},
    {"runtime.neighbour_timeout_s", 1, false, 0.05, 5.0, "s", "a neighbour report older than this is lost",
     [](R& p, const double* v) { p.runtime.neighbour_timeout_s = v[0]; }},
    {"runtime.init_timeout_s", 1, false, 0.1, 120.0, "s", "no odometry this long after start is a FAULT",
     [](R& p, const double* v) { p.runtime.init_timeout_s = v[0]; }},
    {"runtime.fallbacks_to_stop", 1, true, 1, 1000, "periods",
     "consecutive periods of stack fallback (invalid input, failed solve) that latch SAFE_STOP",
     [](R& p, const double* v) { p.runtime.fallbacks_to_stop = static_cast<int>(v[0]); }},
    {"runtime.stop_decel", 1, false, 0.5, 10.0, "m/s^2", "deceleration of a controlled stop",
     [](R& p, const double* v) { p.runtime.stop_decel = v[0]; }},
    {"runtime.degrade_s", 1, false, 0.0, 600.0, "s",
     "a neighbour lost, the truck drives on this long at degrade_speed_factor of v_t before it stops (0: it stops at once)",
     [](R& p, const double* v) { p.runtime.degrade_s = v[0]; }},
    {"runtime.degrade_speed_factor", 1, false, 0.1, 1.0, "-", "v_t driven on with a neighbour lost, as a fraction",
     [](R& p, const double* v) { p.runtime.degrade_speed_factor = v[0]; }},
    {"runtime.degrade_time_gap_s", 1, false, 0.3, 5.0, "s",
     "with its lead lost, the time gap the truck keeps beyond K to what it sees ahead (LiDAR) or the lead's worst case",
     [](R& p, const double* v) { p.runtime.degrade_time_gap_s = v[0]; }},
    {"runtime.shutdown_stop_s", 1, false, 0.0, 5.0, "s",
     "on SIGINT/SIGTERM, the stop command is repeated this long before exit",
     [](R& p, const double* v) { p.runtime.shutdown_stop_s = v[0]; }},
    {"runtime.dds_receive_priority", 1, true, 0, 79, "-",
     "SCHED_FIFO priority of the DDS receive thread, below control's 80 (0: leave it SCHED_OTHER)",
     [](R& p, const double* v) { p.runtime.dds_receive_priority = static_cast<int>(v[0]); }},
    {"runtime.clock_max_rtt_s", 1, false, 0.001, 1.0, "s",
     "a neighbour clock exchange with a longer round trip is not used",
     [](R& p, const double* v) { p.runtime.clock_max_rtt_s = v[0]; }},
    {"runtime.clock_max_error_s", 1, false, 0.0001, 0.1, "s",
     "a neighbour whose clock offset is known less well than this is not heard (its samples cannot be aged)",
     [](R& p, const double* v) { p.runtime.clock_max_error_s = v[0]; }},
    {"runtime.clock_jump_s", 1, false, 0.001, 1.0, "s",
     "a clock exchange this far from the estimate suspends it; three in a row start it again",
     [](R& p, const double* v) { p.runtime.clock_jump_s = v[0]; }},
    // The drive train and the servo, for the VESC motor controller and whoever simulates it.
    {"vesc.id", 1, true, 0, 253, "-", "the VESC's CAN id (its app configuration's controller id)",
     [](R& p, const double* v) { p.vesc.id = static_cast<int>(v[0]); }},
    {"vesc.sender_id", 1, true, 0, 253, "-", "our own CAN id in the VESC's buffer packets (servo)",
     [](R& p, const double* v) { p.vesc.sender_id = static_cast<int>(v[0]); }},
    {"vesc.gear_ratio", 1, false, 1.0, 100.0, "-", "motor turns per wheel turn",
     [](R& p, const double* v) { p.vesc.gear_ratio = v[0]; }},
    {"vesc.wheel_radius_m", 1, false, 0.01, 0.5, "m", "wheel radius",
     [](R& p, const double* v) { p.vesc.wheel_radius_m = v[0]; }},
    {"vesc.motor_pole_pairs", 1, true, 1, 20, "-", "the motor's pole pairs (ERPM = RPM x pole pairs)",
     [](R& p, const double* v) { p.vesc.motor_pole_pairs = static_cast<int>(v[0]); }},
    {"vesc.servo_center", 1, false, 0.0, 1.0, "-", "servo position for straight ahead",
     [](R& p, const double* v) { p.vesc.servo_center = v[0]; }},
    {"vesc.servo_per_rad", 1, false, -5.0, 5.0, "1/rad", "servo position change per radian of steering (sign: left)",
     [](R& p, const double* v) { p.vesc.servo_per_rad = v[0]; }},
    {"vesc.servo_min", 1, false, 0.0, 1.0, "-", "lowest servo position the linkage allows",
     [](R& p, const double* v) { p.vesc.servo_min = v[0]; }},
    {"vesc.servo_max", 1, false, 0.0, 1.0, "-", "highest servo position the linkage allows",
     [](R& p, const double* v) { p.vesc.servo_max = v[0]; }},
    {"vesc.status_timeout_ms", 1, false, 5.0, 1000.0, "ms",
     "no STATUS frame from the VESC this long is a lost link",
     [](R& p, const double* v) { p.vesc.status_timeout_ms = v[0]; }},
    {"vesc.command_timeout_ms", 1, false, 20.0, 10000.0, "ms",
     "the VESC's own command timeout (VESC Tool: App Settings, Timeout; APPCONF_TIMEOUT_MSEC): no command this "
     "long and it brakes the motor. The mock's simulated VESC and convoy-launch's checker use it",
     [](R& p, const double* v) { p.vesc.command_timeout_ms = v[0]; }},

    {"devices.imu_baud", 1, true, 9600, 921600, "baud", "the IMU's serial line rate",
     [](R& p, const double* v) { p.devices.imu_baud = static_cast<int>(v[0]); }},
    {"devices.odometry_domain", 1, true, 0, 232, "-", "the estimator's ROS_DOMAIN_ID (its DDS domain)",
     [](R& p, const double* v) { p.devices.odometry_domain = static_cast<int>(v[0]); }},

    {"lidar.port", 1, true, 0, 65535, "-", "the UDP port the VLP-16 sends its data packets to (0: the kernel picks)",
     [](R& p, const double* v) { p.lidar.port = static_cast<int>(v[0]); }},
    {"lidar.mount_x_m", 1, false, -2.0, 2.0, "m", "the sensor's optical centre ahead of the rear axle",
     [](R& p, const double* v) { p.lidar.mount_x_m = v[0]; }},
    {"lidar.mount_y_m", 1, false, -1.0, 1.0, "m", "the sensor's optical centre left of the truck's axis",
     [](R& p, const double* v) { p.lidar.mount_y_m = v[0]; }},
    {"lidar.mount_z_m", 1, false, 0.01, 3.0, "m", "the sensor's optical centre above the ground",
     [](R& p, const double* v) { p.lidar.mount_z_m = v[0]; }},
    {"lidar.mount_yaw_deg", 1, false, -180.0, 180.0, "deg", "the sensor's forward axis against the truck's heading",
     [](R& p, const double* v) { p.lidar.mount_yaw_deg = v[0]; }},
    {"lidar.min_range_m", 1, false, 0.0, 10.0, "m", "nearer returns are dropped",
     [](R& p, const double* v) { p.lidar.min_range_m = v[0]; }},
    {"lidar.max_range_m", 1, false, 1.0, 200.0, "m", "farther returns are dropped",
     [](R& p, const double* v) { p.lidar.max_range_m = v[0]; }},

    {"perception.enabled", 1, true, 0, 1, "-", "1: run the LiDAR, the masks, the grid and the neighbour check",
     [](R& p, const double* v) { p.perception.enabled = v[0] != 0.0; }},
    {"perception.truck_length_m", 1, false, 0.1, 5.0, "m", "the neighbour trucks' footprint length",
     [](R& p, const double* v) { p.perception.truck_length_m = v[0]; }},
    {"perception.truck_width_m", 1, false, 0.1, 3.0, "m", "the neighbour trucks' footprint width",
     [](R& p, const double* v) { p.perception.truck_width_m = v[0]; }},
    {"perception.truck_height_m", 1, false, 0.05, 3.0, "m", "the neighbour trucks' height",
     [](R& p, const double* v) { p.perception.truck_height_m = v[0]; }},
    {"perception.mask_margin_m", 1, false, 0.0, 2.0, "m", "grown on each side of a neighbour's predicted footprint",
     [](R& p, const double* v) { p.perception.mask_margin_m = v[0]; }},
    {"perception.mask_shadow", 1, true, 0, 1, "-", "1: also remove the sector a neighbour shadows",
     [](R& p, const double* v) { p.perception.mask_shadow = v[0] != 0.0; }},
    {"perception.grid_size_m", 1, false, 1.0, 100.0, "m", "the obstacle grid's side, centred on the truck",
     [](R& p, const double* v) { p.perception.grid_size_m = v[0]; }},
    {"perception.grid_cell_m", 1, false, 0.02, 2.0, "m", "the obstacle grid's cell",
     [](R& p, const double* v) { p.perception.grid_cell_m = v[0]; }},
    {"perception.obstacle_min_height_m", 1, false, 0.0, 2.0, "m", "returns below this are the floor",
     [](R& p, const double* v) { p.perception.obstacle_min_height_m = v[0]; }},
    {"perception.obstacle_max_height_m", 1, false, 0.1, 10.0, "m", "returns above this are overhead",
     [](R& p, const double* v) { p.perception.obstacle_max_height_m = v[0]; }},
    {"perception.check_range_m", 1, false, 1.0, 100.0, "m", "neighbours farther than this are not checked",
     [](R& p, const double* v) { p.perception.check_range_m = v[0]; }},
    {"perception.untrust_after_scans", 1, true, 1, 100, "scans",
     "N: scans in a row that do not see a neighbour where it says it is, before it is untrusted",
     [](R& p, const double* v) { p.perception.untrust_after_scans = static_cast<int>(v[0]); }},
    {"perception.trust_after_scans", 1, true, 1, 1000, "scans", "M: scans in a row that see it again, before it is trusted",
     [](R& p, const double* v) { p.perception.trust_after_scans = static_cast<int>(v[0]); }},
    // The field log (convoyd --log FILE.mcap, --log-dir).
    {"log.rotate_mb", 1, false, 0.0, 1e5, "MiB", "start a new log file once the current one is this large (0: never)",
     [](R& p, const double* v) { p.log.rotate_mb = v[0]; }},
    {"log.rotate_s", 1, false, 0.0, 86400.0, "s", "start a new log file after this long (0: never)",
     [](R& p, const double* v) { p.log.rotate_s = v[0]; }},
    {"log.dir_max_mb", 1, false, 1.0, 1e7, "MiB",
     "--log-dir: the oldest logs there are deleted at start until the rest is below this",
     [](R& p, const double* v) { p.log.dir_max_mb = v[0]; }},
    {"log.sync_s", 1, false, 0.1, 10.0, "s",
     "the log is synced to the disk (fdatasync) at least this often: what a power cut may lose",
     [](R& p, const double* v) { p.log.sync_s = v[0]; }},
};

// Keys whose values are names, not numbers: required, a non-empty string each.
struct TextSpec {
  const char* key;
  const char* meaning;
  void (*assign)(R&, const std::string&);
};
const TextSpec kTextSchema[] = {
    {"devices.can_interface", "SocketCAN interface of the VESC, e.g. can0",
     [](R& p, const std::string& v) { p.devices.can_interface = v; }},
    {"devices.imu_device", "the IMU's serial port, e.g. /dev/ttyACM0",
     [](R& p, const std::string& v) { p.devices.imu_device = v; }},
    {"devices.odometry_topic", "the estimator's ROS 2 topic (rt/<topic> on DDS)",
     [](R& p, const std::string& v) { p.devices.odometry_topic = v; }},
    {"devices.odometry_frame", "the estimator's header.frame_id", [](R& p, const std::string& v) { p.devices.odometry_frame = v; }},
    {"devices.odometry_child_frame", "the estimator's child_frame_id",
     [](R& p, const std::string& v) { p.devices.odometry_child_frame = v; }},
    {"lidar.address", "the IPv4 address the LiDAR driver listens on, e.g. 0.0.0.0",
     [](R& p, const std::string& v) { p.lidar.address = v; }},
    {"perception.cloud_topic", "the ROS 2 topic of the masked cloud (rt/<topic> on DDS)",
     [](R& p, const std::string& v) { p.perception.cloud_topic = v; }},
};

void read_texts(const yaml::Document& doc, R& out) {
  for (const TextSpec& t : kTextSchema) {
    const YAML::Node n = detail::lookup(doc.root(), t.key);
    if (!n.IsDefined() || n.IsNull()) doc.fail(std::string("missing key '") + t.key + "' (" + t.meaning + ")");
    if (!n.IsScalar() || n.Scalar().empty()) doc.fail(n, std::string("key '") + t.key + "' must be a name (" + t.meaning + ")");
    t.assign(out, n.Scalar());
  }
}

const char* const kOtherKeys[] = {"controller_file",        "hal",
                                  "devices.can_interface",  "devices.imu_device",
                                  "devices.odometry_topic", "devices.odometry_frame",
                                  "devices.odometry_child_frame", "lidar.address",
                                  "perception.cloud_topic"};

}  // namespace

std::span<const BasicParamSpec<TruckConfig>> truck_schema() { return kTruckSchema; }

TruckConfig parse_truck_config(const std::string& text, const std::string& source,
                               const std::string* controller_text) {
  const yaml::Document doc = yaml::Document::parse(text, source);
  if (!doc.root().IsMap()) doc.fail("expected a map with controller_file, truck and runtime");

  TruckConfig c;
  c.source = source;
  read_schema<TruckConfig>(doc, std::span<const BasicParamSpec<R>>(kTruckSchema), c, kOtherKeys);
  read_texts(doc, c);
  if (c.vesc.servo_min >= c.vesc.servo_max) {
    doc.fail(detail::lookup(doc.root(), "vesc.servo_min"), "key 'vesc.servo_min' must be below vesc.servo_max");
  }
  if (c.lidar.min_range_m >= c.lidar.max_range_m) {
    doc.fail(detail::lookup(doc.root(), "lidar.min_range_m"), "key 'lidar.min_range_m' must be below lidar.max_range_m");
  }
  if (c.perception.obstacle_min_height_m >= c.perception.obstacle_max_height_m) {
    doc.fail(detail::lookup(doc.root(), "perception.obstacle_min_height_m"),
             "key 'perception.obstacle_min_height_m' must be below perception.obstacle_max_height_m");
  }
  if (c.perception.grid_size_m / c.perception.grid_cell_m > kGridMaxCellsPerSide + 1e-9) {
    doc.fail(detail::lookup(doc.root(), "perception.grid_size_m"),
             "key 'perception.grid_size_m' / perception.grid_cell_m is " +
                 std::to_string(static_cast<int>(std::ceil(c.perception.grid_size_m / c.perception.grid_cell_m))) +
                 " cells, more than the grid's " + std::to_string(kGridMaxCellsPerSide) +
                 " per side: make the cell larger or the grid smaller");
  }
  if (c.runtime.truck_index > c.runtime.convoy_size) {
    doc.fail(detail::lookup(doc.root(), "truck.index"),
             "key 'truck.index' = " + std::to_string(c.runtime.truck_index) + " exceeds truck.convoy_size = " +
                 std::to_string(c.runtime.convoy_size));
  }
  const YAML::Node cf = doc.root()["controller_file"];
  if (!cf || !cf.IsScalar() || cf.Scalar().empty()) {
    doc.fail(cf, "missing key 'controller_file' (path of the controller parameter file, relative to this file)");
  }
  const YAML::Node hal = doc.root()["hal"];
  if (!hal || !hal.IsScalar() || hal.Scalar().empty()) {
    doc.fail(hal, "missing key 'hal' (the HAL backend this truck runs, e.g. mock)");
  }
  c.hal = hal.Scalar();
  c.hal_where = source + ":" + std::to_string(hal.Mark().line + 1);
  std::filesystem::path p(cf.Scalar());
  if (p.is_relative()) p = std::filesystem::path(source).parent_path() / p;
  c.controller_file = p.lexically_normal().string();
  c.controller = controller_text ? parse_controller_config(*controller_text, c.controller_file)
                                 : load_controller_config(c.controller_file);
  // The planner's cell-to-path lookup holds for grid cells up to its maximum; a coarser
  // grid would make it find no path and stop the truck in front of every obstacle.
  const auto& lp = c.controller.planner.paths;
  if (c.perception.enabled && c.controller.planner.enabled && c.perception.grid_cell_m > lp.grid_resolution_max_m + 1e-12) {
    doc.fail(detail::lookup(doc.root(), "perception.grid_cell_m"),
             "key 'perception.grid_cell_m' = " + std::to_string(c.perception.grid_cell_m) +
                 " m is coarser than the local planner's planner.grid_resolution_max_m = " +
                 std::to_string(lp.grid_resolution_max_m) + " m in " + c.controller_file +
                 ": make the cell smaller or raise the planner's maximum");
  }
  return c;
}

TruckConfig load_truck_config(const std::string& path) {
  return parse_truck_config(yaml::read_file(path, "truck config"), path);
}

}  // namespace convoy::config
