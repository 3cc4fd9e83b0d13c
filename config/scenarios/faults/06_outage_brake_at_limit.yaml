# Fault campaign (convoy-sim faults): the hard stop at the deceleration limit. As
# 05_outage_hard_stop, and the leader's vehicle also brakes at its limit from 20 s
# (fault `brake`: speed 0 to the motor controller whatever the truck commands), so it
# stands in v^2 / (2 * 6 m/s^2) = 5.3 m plus its lag, while for 2 s no follower hears it.
name: outage_brake_at_limit
description: 2 s outage of every link from 20 s while the leader brakes from 8 m/s at the deceleration limit (brake fault, leader_speed_profile to 0)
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
faults:
  - {kind: brake, truck: 1, at_s: 20.0, for_s: 10.0}
check:
  min_gap_m: 0.5
  # Allowances as in 05_outage_hard_stop: 1.2 m of lag at 8 m/s, and for a follower 4 m
  # more for the 0.5 s neighbour timeout.
  stops:
    - {trucks: [1], from_s: 20.0, by_s: 24.0, decel: 6.0, allowance_m: 1.2}
    - {trucks: [2, 3], from_s: 20.0, by_s: 24.0, decel: 6.0, allowance_m: 5.2}
