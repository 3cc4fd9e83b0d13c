# Fault campaign (convoy-sim faults): every message 200 ms late (and 2 % lost).
name: latency_200ms
description: 200 ms one-way latency, infinity loop at 6 m/s
duration_s: 60
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link: {rate_hz: 50, latency_s: 0.2, drop: 0.02}
check:
  min_gap_m: 0.5
