# Tight turns: waypoints known to the leader only (paper 6.3).
name: tight_turns
description: zig-zag of sharp turns; followers only see the trucks ahead
duration_s: 45
trucks: 3
target_speed: 4.0
path:
  type: waypoints
  points: [[0, 0], [20, 0], [26, 7], [32, 0], [44, 0], [50, -7], [56, 0], [68, 0], [74, 7], [80, 0], [92, 0],
           [98, -7], [104, 0], [116, 0], [122, 7], [128, 0], [150, 0], [200, 0]]
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
