# A fault scenario whose check cannot pass: a 50 m margin for trucks started 5 m apart.
# tests/integration/test_faults.cpp runs `convoy-sim faults --scenarios` on this folder
# and expects exit code 1 with the failure named.
name: impossible_margin
description: no fault, a margin no convoy keeps
duration_s: 5
trucks: 3
target_speed: 4.0
path: {type: line, length: 200}
start: {gap: 5.0}
check:
  min_gap_m: 50
