# Fault campaign (convoy-sim faults): truck 2's odometry jumps 1 m forward at 20 s and
# stays off. It falls back 1 m behind its lead; its follower, which keeps its distance
# to what truck 2 reports, closes in by 1 m.
name: odometry_jump
description: truck 2's odometry 1 m ahead of the truth from 20 s, straight road at 6 m/s
duration_s: 40
trucks: 3
target_speed: 6.0
path: {type: line, length: 400}
path_known_to_followers: false
start: {gap: 5.0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
faults:
  - {kind: odometry_jump, truck: 2, at_s: 20.0, dx: 1.0, dy: 0.0}
check:
  min_gap_m: 0.5
  max_offset_m: 0.5
