# String stability (the convoy-quality issue): the first truck's target speed swings
# 5 +- 1 m/s at 0.2 Hz on a straight road; the followers take theirs from their lead, as
# always. convoy-sim run reports string_gain_max and speed_gain_max over the run's second
# half (app/sim/README.md, "String stability"); --trucks 10 or 20, --speed overrides the
# profile (no excitation: the gains are null).
name: string_stability
description: 600 m straight road, 20 trucks, leader's target speed 5 +- 1 m/s at 0.2 Hz from 10 s
duration_s: 60
trucks: 20
target_speed: 5.0
leader_speed_profile: {mean: 5.0, amplitude: 1.0, frequency_hz: 0.2, from_s: 10}
path: {type: line, length: 600}
path_known_to_followers: true
start: {gap: 3.0}   # the desired gap at 5 m/s (k_min_gap + lambda1 v)
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
