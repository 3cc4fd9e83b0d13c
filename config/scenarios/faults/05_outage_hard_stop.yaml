# Fault campaign (convoy-sim faults): the leader's target speed drops from 8 m/s to 0 at
# 20 s, and at the same moment every link goes silent for 2 s, so no follower hears of
# the stop. The leader's own controller stops it (a commanded stop, not an emergency
# brake: 06_outage_brake_at_limit is that); the followers find out from the silence.
name: outage_hard_stop
description: 2 s outage of every link from 20 s while the leader's target speed drops from 8 m/s to 0 (leader_speed_profile)
duration_s: 30
trucks: 3
target_speed: 8.0
leader_speed_profile: [[0, 8.0], [20.0, 8.0], [20.02, 0.0]]
path: {type: line, length: 400}
path_known_to_followers: false
start: {gap: 5.0}
link:
  rate_hz: 50
  latency_s: 0.01
  drop: 0.02
  outages: [[20.0, 22.0]]
check:
  min_gap_m: 0.5
  # Everyone stands by 24 s (the outage ends at 22 s). Allowances: 1.2 m is 8 m/s over the
  # speed loop's 0.15 s lag; a follower adds 4 m, 8 m/s over runtime.neighbour_timeout_s
  # (0.5 s), after which it stops at the deceleration limit (vehicle.accel_min, 6 m/s^2).
  # The leader, told to stop, stops at least as hard as a controlled stop
  # (runtime.stop_decel, 3 m/s^2).
  stops:
    - {trucks: [1], from_s: 20.0, by_s: 24.0, decel: 3.0, allowance_m: 1.2}
    - {trucks: [2, 3], from_s: 20.0, by_s: 24.0, decel: 6.0, allowance_m: 5.2}
