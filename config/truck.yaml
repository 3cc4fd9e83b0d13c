# convoyd: one truck's runtime configuration. Every key is required; a value outside its
# range, an unknown key or a missing key stops convoyd at start-up with an error naming
# this file, the line and the key. The schema lives in config/src/truck_config.cpp.

controller_file: controller.yaml   # controller parameters, relative to this file
hal: mock                # HAL backend this truck runs: mock (the simulated truck) or vesc (the real one); convoyd --hal overrides it

truck:
  index: 1                 # [-] place in the convoy, 1 = first (the leader), allowed [1, 64], <= convoy_size
  convoy_size: 1           # [-] trucks in the convoy, allowed [1, 64]

runtime:
  stall_missed_deadlines: 3  # [-] N: control deadlines missed in a row that trip the stall guard, allowed [1, 50]
  stall_ms: 100.0          # [ms] T: no completed control period this long trips the stall guard, allowed [10, 2000]
  ego_timeout_s: 0.1       # [s] odometry older than this latches SAFE_STOP, allowed [0.01, 2]
  neighbour_timeout_s: 0.5 # [s] a neighbour report older than this is lost, allowed [0.05, 5]
  init_timeout_s: 5.0      # [s] no odometry this long after start is a FAULT, allowed [0.1, 120]
  fallbacks_to_stop: 25    # [periods] fallback periods in a row that latch SAFE_STOP, allowed [1, 1000]
  stop_decel: 3.0          # [m/s^2] deceleration of a controlled stop, allowed [0.5, 10]
  # Degrade, don't stop: a neighbour silent beyond neighbour_timeout_s (not one the LiDAR contradicts, which stops the truck) leaves it driving on at a reduced speed, behind what its LiDAR sees ahead or its lead's worst case, then stopping; it rejoins when the neighbour is back.
  degrade_s: 10.0          # [s] how long the truck drives on with a neighbour lost before it stops; 0 stops it at once, allowed [0, 600]
  degrade_speed_factor: 0.5  # [-] the fraction of v_t it drives on at, passed down to its followers, allowed [0.1, 1]
  degrade_time_gap_s: 1.0  # [s] with its lead lost, the time gap it keeps beyond K (gains.k_min_gap) to the truck ahead, allowed [0.3, 5]
  shutdown_stop_s: 0.2     # [s] on SIGINT/SIGTERM the stop command is repeated this long, allowed [0, 5]
  dds_receive_priority: 55 # [-] SCHED_FIFO priority of the DDS receive thread, below control's 80; 0 leaves it SCHED_OTHER, as does a process without CAP_SYS_NICE (with a warning), allowed [0, 79]
  # Neighbour clocks: each truck estimates its neighbours' clocks against its own by two-way time stamps over DDS (as NTP does), and ages their samples from that, never from two wall clocks.
  clock_max_rtt_s: 0.05    # [s] a clock exchange with a longer round trip is not used, allowed [0.001, 1]
  clock_max_error_s: 0.01  # [s] a neighbour whose clock offset is known less well than this is not heard (0.08 m at 8 m/s), allowed [0.0001, 0.1]
  clock_jump_s: 0.02       # [s] an exchange this far from the estimate suspends it; three in a row start it again (the neighbour rebooted), allowed [0.001, 1]

# The VESC motor controller, the drive train and the steering servo. Measure them on your
# truck: these are a Traxxas Slash 4x4 with a 4-pole motor and the stock 15/54 gearing.
vesc:
  id: 5                    # [-] the VESC's CAN id (its app configuration's controller id), allowed [0, 253]
  sender_id: 10            # [-] our own CAN id in the VESC's buffer packets (servo), allowed [0, 253]
  gear_ratio: 9.8          # [-] motor turns per wheel turn (54/15 spur x 2.72 internal), allowed [1, 100]
  wheel_radius_m: 0.054    # [m] wheel radius, allowed [0.01, 0.5]
  motor_pole_pairs: 2      # [-] the motor's pole pairs (ERPM = RPM x pole pairs), allowed [1, 20]
  servo_center: 0.5        # [-] servo position for straight ahead, allowed [0, 1]
  servo_per_rad: -0.9      # [1/rad] servo position change per radian of steering, positive left; sign per linkage, allowed [-5, 5]
  servo_min: 0.1           # [-] lowest servo position the linkage allows, allowed [0, 1], below servo_max
  servo_max: 0.9           # [-] highest servo position the linkage allows, allowed [0, 1]
  status_timeout_ms: 100.0 # [ms] no STATUS frame from the VESC this long is a lost link (SAFE_STOP until it is back and reset), allowed [5, 1000]
  command_timeout_ms: 100.0  # [ms] the VESC's own command timeout, the app setting Timeout in VESC Tool (APPCONF_TIMEOUT_MSEC; the firmware ships 1000): no command this long and the VESC brakes with its Timeout Brake Current (set that too: at 0 A it only releases the motor). The mock's simulated VESC and convoy-launch's checker stop a silent truck this way, allowed [20, 10000]

# Where the real truck's devices are (the mock backend simulates them and uses only imu_baud).
devices:
  can_interface: can0          # SocketCAN interface of the VESC (up before convoyd: ip link set can0 type can bitrate 500000 restart-ms 100 up)
  imu_device: /dev/ttyACM0     # the IMU's serial port (MicroStrain MIP)
  imu_baud: 115200             # [baud] the IMU's serial line rate, allowed [9600, 921600]
  odometry_domain: 0           # [-] the estimator's ROS_DOMAIN_ID, allowed [0, 232]
  odometry_topic: odom         # the estimator's ROS 2 topic (rt/odom on DDS), nav_msgs/Odometry
  odometry_frame: map          # its header.frame_id
  odometry_child_frame: base_link  # its child_frame_id

# The LiDAR: a Velodyne VLP-16 sending its data packets over UDP (hal/lidar/README.md).
# The mock HAL simulates the same sensor at the same place and sends real packets to the
# driver on 127.0.0.1.
lidar:
  address: 0.0.0.0         # the IPv4 address the driver listens on (the VLP-16 sends to the host its web page names)
  port: 2368               # [-] the VLP-16's data port (its web page: Data Port), allowed [0, 65535]; the mock HAL ignores it (127.0.0.1, a port the kernel picks)
  mount_x_m: 0.20          # [m] the optical centre ahead of the rear axle, allowed [-2, 2]
  mount_y_m: 0.0           # [m] ...left of the truck's axis, allowed [-1, 1]
  mount_z_m: 0.25          # [m] ...above the ground, allowed [0.01, 3]
  mount_yaw_deg: 0.0       # [deg] the sensor's forward axis against the truck's heading, allowed [-180, 180]
  min_range_m: 0.4         # [m] nearer returns are dropped (the sensor's own truck, its blind zone), allowed [0, 10], below max_range_m
  max_range_m: 100.0       # [m] farther returns are dropped, allowed [1, 200]

# Perception (perception/README.md): every point on truck i-1's and i+1's predicted
# footprint (and the sector each shadows) is removed before the cloud goes to the
# estimator and into the obstacle grid; the LiDAR checks that the neighbours are where
# they say they are.
perception:
  enabled: 1               # [-] 1: run the LiDAR driver, the masks, the grid and the check; 0: none of it, allowed [0, 1]
  truck_length_m: 0.57     # [m] the neighbours' footprint length, allowed [0.1, 5]
  truck_width_m: 0.30      # [m] ...width, allowed [0.1, 3]
  truck_height_m: 0.30     # [m] ...height with their LiDAR, allowed [0.05, 3]
  mask_margin_m: 0.10      # [m] grown on each side of a neighbour's predicted footprint (latency, odometry, range noise), allowed [0, 2]
  mask_shadow: 1           # [-] 1: also remove the sector behind a neighbour (multipath, not the scene), allowed [0, 1]
  grid_size_m: 20.0        # [m] the obstacle grid's side, centred on the truck, allowed [1, 100], at most 256 cells
  grid_cell_m: 0.1         # [m] its cell, allowed [0.02, 2]
  obstacle_min_height_m: 0.10  # [m] returns below this are the floor, allowed [0, 2], below obstacle_max_height_m
  obstacle_max_height_m: 1.5   # [m] returns above this are overhead (the truck passes under), allowed [0.1, 10]
  check_range_m: 20.0      # [m] neighbours farther than this are not checked, allowed [1, 100]
  untrust_after_scans: 3   # [scans] N: scans in a row with a clear view and nothing where a neighbour says it is, before it is untrusted (DEGRADED), allowed [1, 100]
  trust_after_scans: 5     # [scans] M: scans in a row that see it again, before it is trusted, allowed [1, 1000]
  cloud_topic: convoy/points_masked  # the masked cloud's ROS 2 topic (rt/convoy/points_masked, sensor_msgs/PointCloud2, domain devices.odometry_domain). Every truck writes this topic: keep the estimators' domain off the mesh (or give each truck its own topic), or each estimator hears every truck's cloud

# The field log: convoyd --log FILE.mcap or --log-dir DIR (the systemd unit's default, in
# its state directory). convoy-log reads it (app/fieldlog/README.md).
log:
  rotate_mb: 256.0         # [MiB] start a new file (FILE.1.mcap, FILE.2.mcap, ...) once the current one is this large; 0: never, allowed [0, 100000]
  rotate_s: 3600.0         # [s] ...or after this long; 0: never, allowed [0, 86400]
  dir_max_mb: 8192.0       # [MiB] --log-dir (the systemd unit): at start the oldest convoyd-truck*.mcap there are deleted until the rest is below this, so a full disk never keeps a truck from starting, allowed [1, 10000000]
  sync_s: 1.0              # [s] the log is synced to the disk (fdatasync) at least this often: the most a power cut loses, allowed [0.1, 10]
