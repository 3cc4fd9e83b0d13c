# Straight line from scattered starting positions (paper 6.1).
name: straight
description: 400 m straight line, trucks start scattered along and across the path
duration_s: 40
trucks: 3
target_speed: 5.0
path: {type: line, length: 400}
path_known_to_followers: false   # followers drive on the leader's breadcrumbs
start: {gap: 6.0, scatter: 1.5}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
