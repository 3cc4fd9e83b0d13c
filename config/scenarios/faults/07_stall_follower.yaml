# Fault campaign (convoy-sim faults): the middle truck's convoyd is stopped (SIGSTOP) for
# 3 s at 20 s: no step, no command, no message. Its motor controller's command timeout
# (1 s, the VESC's APPCONF_TIMEOUT_MSEC) brakes its vehicle at the deceleration limit; its
# neighbours lose it after runtime.neighbour_timeout_s (0.5 s). Truck 3, following on
# breadcrumbs without a LiDAR, closes up behind its lead's worst case (its last report
# braked at the limit) and stands. Truck 1 degrades and drives on at half its v_t
# (runtime.degrade_*), waits when truck 2 is heard again far behind, and the convoy forms
# again.
name: stall_follower
description: truck 2 stalled (no steps, commands or messages) for 3 s from 20 s, infinity loop at 6 m/s
duration_s: 40
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
faults:
  - {kind: stall, truck: 2, at_s: 20.0, for_s: 3.0}
check:
  min_gap_m: 0.5
  stops:
    # 1 s at 6 m/s before the timeout, 1 m for the lag.
    - {trucks: [2], from_s: 20.0, by_s: 23.0, decel: 6.0, allowance_m: 7.0}
    # 0.5 s at 6 m/s before the neighbour is lost, 1 m for the lag.
    - {trucks: [3], from_s: 20.0, by_s: 23.0, decel: 6.0, allowance_m: 4.0}
  drives:
    # 3 s at half of 6 m/s, less the slowing down.
    - {trucks: [1], from_s: 20.5, to_s: 23.0, min_distance_m: 6.0}
  rejoined: true
