#pragma once

namespace convoy::stack {

// A neighbour's last report as received (the minimal neighbour state).
struct NeighbourReport {
  double t_sample = 0.0;  // [s], when the sender sampled its state
  double px = 0, py = 0, yaw = 0, v = 0;  // world frame, rear axle [m, m, rad, m/s]
  double steer = 0.0;     // [rad]
};

}  // namespace convoy::stack
