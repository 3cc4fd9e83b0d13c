# Fault campaign (convoy-sim faults): every link silent for 10 s at 20 s on the infinity
# loop at 6 m/s, the path known to every truck, every truck's LiDAR and perception in the
# loop. Degrade, don't stop (runtime.degrade_*): truck 1, its follower lost, drives on at
# half its v_t; trucks 2 and 3, their leads lost, drive on at that speed behind what their
# LiDARs see ahead (the lead, no longer masked), at a time gap of 1 s beyond K; everyone
# rejoins when the link is back.
name: outage_10s_degrade
description: 10 s outage of every link from 20 s, infinity loop at 6 m/s, path known, LiDAR on
duration_s: 40
lidar: true
trucks: 3
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 4}
path_known_to_followers: true
start: {gap: 5.0, s: 0}
link:
  rate_hz: 50
  latency_s: 0.01
  drop: 0.02
  outages: [[20.0, 30.0]]
check:
  min_gap_m: 0.5
  drives:
    # measured 33.2, 30.0 and 27.6 m: about 3 m/s once the gap is open
    - {trucks: [1, 2, 3], from_s: 20.0, to_s: 30.0, min_distance_m: 22.0}
  rejoined: true
