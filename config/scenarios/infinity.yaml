# High-speed infinity loop: two 20 m circles (paper 6.2); run at 4..8 m/s with --speed.
name: infinity
description: figure eight of two 20 m radius circles
duration_s: 60
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
