# Fault campaign (convoy-sim faults): truck 2's convoy solver reports divergence in every
# period from 20 s for 2 s, through the solver's own failure path. The truck brakes on its
# fallback (control.fallback_decel) and after runtime.fallbacks_to_stop periods latches
# SAFE_STOP (runtime.stop_decel); its follower stops behind it.
name: solver_divergence
description: truck 2's solver diverges for 2 s from 20 s, infinity loop at 6 m/s
duration_s: 40
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
faults:
  - {kind: solver_divergence, truck: 2, at_s: 20.0, for_s: 2.0}
check:
  min_gap_m: 0.5
  stops:
    - {trucks: [2], from_s: 20.0, by_s: 25.0, decel: 3.0, allowance_m: 2.0}
    - {trucks: [3], from_s: 20.0, by_s: 25.0, decel: 3.0, allowance_m: 4.0}
