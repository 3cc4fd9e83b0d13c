# Convoy controller parameters for one truck (Traxxas 1/10 chassis, 50 Hz control).
# Every key is required. Each line gives the unit and the allowed range; a value outside
# the range, an unknown key or a missing key stops convoyd at start-up with an error
# naming this file, the line and the key. The schema lives in config/src/controller_config.cpp.

vehicle:
  wheelbase_m: 0.33        # [m] rear to front axle, allowed [0.1, 2.0]
  accel_min: -6.0          # [m/s^2] strongest braking, allowed [-15, -0.1]
  accel_max: 4.0           # [m/s^2] strongest acceleration, allowed [0.1, 15]
  steer_max: 0.45          # [rad] steering limit, symmetric, allowed [0.05, 0.8]
  speed_max: 10.0          # [m/s] fastest speed ever commanded (faster station commands are clamped), allowed [0.5, 12]

control:
  period_s: 0.02           # [s] control period and model step, allowed [0.005, 0.2]
  horizon: 40              # [steps] iLQR horizon N, allowed 20, 40 or 80
  fallback_decel: 3.0      # [m/s^2] braking on invalid input or failed solve, allowed [0.5, 15]

cost:
  # Diagonals over the state (px [m], py [m], yaw [rad], v [m/s]) and control (accel, steer).
  q_traj: [1.0, 1.0, 0.5, 0.5]       # Q, path tracking; each allowed [0, 1e6]
  q_terminal: [2.0, 2.0, 1.0, 1.0]   # Q_f, terminal path tracking; each allowed [0, 1e6]
  r: [0.1, 40.0]                     # R on (accel, steer): the steering weight smooths the period-to-period steering (tight turns: e_m1 0.107 -> 0.102 m, seeds 1-6); each allowed [1e-6, 1e6]
  q_lead: [4.0, 4.0, 0.0, 0.2]       # Q_lead, toward d_ref behind the lead; each allowed [0, 1e6]
  q_follow: [2.0, 2.0, 0.0, 0.1]     # Q_follow, toward d_ref ahead of the follower; each allowed [0, 1e6]

convoy:
  lambda1: 0.2             # [s] d_ref gain on target speed, allowed [0, 5]
  lambda2: 0.5             # [s] d_ref gain on speed difference (rear - front), allowed [0, 5]
  k_min_gap: 2.0           # [m] K, minimum gap, d_ref >= K, allowed [0.5, 20]
  w_near: 2.0              # [-] weight growth when closer than d_ref, allowed [0, 100]
  w_far: 1.0               # [-] weight growth when farther than d_ref, allowed [0, 100]
  w_max: 10.0              # [-] cap on w_{i,j}, allowed [1, 1000]
  dist_floor: 0.1          # [m] lower bound of dist_{i,j} in w_{i,j}, allowed [0.01, 5]
  projection_window: 15.0  # [m] path search window around a known arc length, allowed [1, 200]
  pull_max: 3.0            # [m] how far a far-off neighbour may pull along the path (not in the paper, see control/README.md), allowed [0.5, 50]

solver:
  max_iterations: 1        # [-] hard cap per period (1 = real-time iteration), allowed whole numbers [1, 100]
  cost_tolerance: 1.0e-4   # [-] relative cost decrease that ends a solve, allowed [1e-12, 0.1]
  step_tolerance: 1.0e-4   # [-] relative step that ends a solve, allowed [1e-12, 0.1]
  mu_init: 1.0e-6          # [-] initial regularisation, allowed [0, 1e3]
  mu_min: 1.0e-9           # [-] regularisation below this becomes 0, allowed [0, 1e-3]
  mu_max: 1.0e8            # [-] regularisation above this aborts, allowed [1, 1e12]
  mu_factor: 1.6           # [-] regularisation growth base, allowed [1.01, 10]
  armijo: 1.0e-4           # [-] min actual/expected reduction, allowed [0, 0.5]
  line_search_steps: 10    # [-] backtracking steps, allowed whole numbers [1, 30]

planner:
  # Algorithm 1 (paper 4.3-4.4): the convoy trajectory checked against perception's
  # obstacle grid; while blocked, a FALCO-style path set, alpha's speed and a path-following
  # iLQR drive (control/README.md, "Local planner").
  enabled: 1               # [-] 1 on, 0 off (the convoy controller alone), allowed 0 or 1
  length_m: 0.57           # [m] this truck's body length, allowed [0.1, 5]
  width_m: 0.30            # [m] this truck's body width, allowed [0.1, 3]
  margin_m: 0.10           # [m] clearance added on every side, allowed [0, 1]
  steer_max: 0.25          # [rad] the paths' steering bound (at most vehicle.steer_max), allowed [0.01, 0.8]
  path_length_m: 4.0       # [m] each path's arc length, allowed [0.5, 20]
  first_steer_levels: 9    # [-] steering levels of a path's first half, allowed whole numbers [1, 64]
  second_steer_levels: 5   # [-] ...of its second half (first x second <= 256), allowed whole numbers [1, 64]
  sample_spacing_m: 0.1    # [m] between a path's samples, allowed [0.02, 1]
  lookup_cell_m: 0.1       # [m] cell of the grid-cell to path lookup, allowed [0.02, 1]
  grid_resolution_max_m: 0.1  # [m] coarsest grid handled (perception.grid_resolution_m must not exceed it), allowed [0.02, 1]
  free_checks_to_leave: 5  # [periods] free checks before the convoy controller drives again, allowed whole numbers [1, 1000]
  lookahead_min_m: 1.0     # [m] D_LookAhead at standstill, allowed [0, 20]
  lookahead_gain_s: 0.4    # [s] D_LookAhead's growth with v_t, allowed [0, 5]
  lambda3: 0.1             # [1/m] alpha's gain on the lead beyond d_ref, allowed [0, 10]
  lambda4: 0.02            # [1/m] alpha's gain on the follower's distance, allowed [0, 10]
  clearance_weight: 0.3    # [rad/m] path score per metre of clearance, allowed [0, 100]
  previous_weight: 0.1     # [rad/m] path score lost per metre away from last period's path (keeps to one side), allowed [0, 100]
  max_direction_error_rad: 1.0  # [rad] no path is taken ending further than this off theta_T, allowed [0.1, 3.1416]
  lateral_accel_max: 4.0   # [m/s^2] v_T's cap on the chosen path's tightest arc, allowed [0.5, 20]
  stop_buffer_m: 0.2       # [m] a path's free start must exceed the stopping distance by this; v_T stops this short, allowed [0.05, 5]
  q_path: [4.0, 4.0, 1.0, 1.0]           # path follower on (px, py, yaw, v); each allowed [0, 1e6]
  q_path_terminal: [8.0, 8.0, 2.0, 2.0]  # its terminal weights; each allowed [0, 1e6]
  r_path: [0.1, 1.0]       # its R on (accel, steer), lighter on steering than cost.r; each allowed [1e-6, 1e6]
  solver_iterations: 2     # [-] path follower's iLQR iterations a period, allowed whole numbers [1, 100]
