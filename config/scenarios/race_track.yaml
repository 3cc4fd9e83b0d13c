# Race track at 4 m/s with truck 2 unable to exceed 3 m/s (paper 6.5).
name: race_track
description: stadium track, 80 m straights and 15 m radius turns; truck 2 capped at 3 m/s
duration_s: 60
trucks: 3
target_speed: 4.0
path:
  type: waypoints
  closed: true
  loops: 3
  points: [[0, 0], [40, 0], [80, 0], [90.6, 4.4], [95, 15], [90.6, 25.6], [80, 30], [40, 30], [0, 30],
           [-10.6, 25.6], [-15, 15], [-10.6, 4.4]]
path_known_to_followers: false
start: {gap: 5.0, s: 20}
speed_caps: [{truck: 2, max_speed: 3.0}]
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
