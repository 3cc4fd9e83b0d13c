# Fault campaign (convoy-sim faults): 90 % independent loss at 8 m/s on a straight road.
# The path check catches lateral instability: a truck more than 0.5 m off the line.
name: loss_90_straight_8mps
description: 90 % independent loss, straight road at 8 m/s, followers on breadcrumbs
duration_s: 60
trucks: 3
target_speed: 8.0
path: {type: line, length: 700}
path_known_to_followers: false
start: {gap: 5.0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.9}
check:
  min_gap_m: 0.5
  max_offset_m: 0.5
