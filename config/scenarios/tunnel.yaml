# Tunnel: narrow walls; the first truck is stuck for 8 s, then released (paper 6.4).
name: tunnel
description: 2.4 m wide tunnel, first truck held still for the first 8 s
duration_s: 40
trucks: 3
target_speed: 4.0
path: {type: line, length: 200, origin: [0, 0]}
path_known_to_followers: false
start: {gap: 5.0, s: 10}
leader_hold_s: 8.0
obstacles:
  walls: [[-5, 1.2, 200, 1.2], [-5, -1.2, 200, -1.2]]
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
