#pragma once
// The paper's "Base Controller" (section 6): follow-the-leader on the predecessor only,
// no follower feedback and no prediction.
//  * Speed: adaptive inter-robot distance control after Zhao et al. The desired gap
//    grows with speed, d_des = K + h v (the same steady-state gap as the convoy
//    controller's d_ref at equal speeds), and the speed command is the predecessor's
//    speed corrected by the gap error and its rate:
//      v_cmd = v_lead + k_gap (d - d_des) + k_rate (v_lead - v).
//  * Steering: pure pursuit on the predecessor's path (Bayuwindra et al.), look-ahead
//    L_d = l_min + l_gain v.
//  * A truck without a predecessor tracks the path at the target speed.
// Gains were tuned on the straight-line scenario for this controller's own best; the
// values and how they were chosen are in app/sim/README.md ("Base controller").
#include <optional>

#include "convoy/control/path.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

struct BaseParams {
  double wheelbase = 0.33;       // [m]
  double steer_max = 0.45;       // [rad]
  double min_gap = 2.0;          // K [m]
  double headway = 0.2;          // h [s]
  double k_gap = 2.4;            // [1/s]
  double k_rate = 0.0;           // [-]
  double lookahead_min = 1.0;    // [m]
  double lookahead_gain = 0.35;  // [s]
  double max_speed = 12.0;       // [m/s]; stack::BaseStack lowers it to vehicle.speed_max
  double projection_window = 15.0;  // [m]
};

struct BaseCommand {
  double speed = 0.0;  // [m/s]
  double steer = 0.0;  // [rad]
  double gap = kNaN;   // along-path distance to the predecessor [m]
  double ego_s = kNaN;
  bool valid = false;  // false: non-finite input or no usable path; speed 0
};

class BaseController {
 public:
  explicit BaseController(const BaseParams& p) : p_(p) {}
  BaseCommand step(const Path& path, const State& ego, const std::optional<State>& lead,
                   double target_speed);
  [[nodiscard]] const BaseParams& params() const { return p_; }
  // The arc length the next step projects the truck from (NaN: its own, or afresh); a
  // hint moves the truck to another stretch, so its predecessor is looked for afresh there.
  [[nodiscard]] double ego_s() const { return ego_s_; }
  void hint_ego_s(double s) {
    ego_s_ = s;
    lead_s_ = kNaN;
  }

 private:
  BaseParams p_;
  double ego_s_ = kNaN;
  double lead_s_ = kNaN;
};

}  // namespace convoy::control
