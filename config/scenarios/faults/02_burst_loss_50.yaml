# Fault campaign (convoy-sim faults): 50 % of all messages lost, in bursts.
# Gilbert-Elliott: pi_bad = 0.24 / (0.24 + 0.25) = 0.490; loss = 0.490 * 1.0 + 0.510 * 0.02 = 0.50;
# a bad spell lasts 1 / 0.25 = 4 messages (80 ms at 50 Hz) on average.
name: burst_loss_50
description: 50 % bursty loss (Gilbert-Elliott, bad spells of 4 messages), infinity loop at 6 m/s
duration_s: 60
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: false
start: {gap: 5.0, s: 0}
link:
  rate_hz: 50
  latency_s: 0.01
  drop: 0.02
  burst: {p_good_bad: 0.24, p_bad_good: 0.25, drop_bad: 1.0}
check:
  min_gap_m: 0.5
