#pragma once
// References of the convoy cost (paper section 4.2):
//  * x_traj: the truck's own path-tracking reference, from its projection on the path
//    forward at the target speed, heading of the path, speed v_t; for a truck with a
//    lead, never beyond the lead reference (then at the lead's predicted speed);
//  * x_ref(i-1,i): predicted lead positions moved d_ref back along the path;
//  * x_ref(i,i+1): predicted follower positions moved d_ref forward along the path;
//  * neighbour predictions: open-loop rollouts of the same model from the neighbour's
//    current state, holding its current speed (accel 0) and steering; not in the paper:
//    a neighbour given a negative NeighbourState::accel (app/stack's stale lead) is
//    rolled out braking at it down to a standstill;
//  * d_ref = lambda1 v_t + lambda2 (v_rear - v_front) + K for each pair, not below K;
//  * w_{i,j} from the current Euclidean distance, multiplying Q_lead and Q_follow;
//  * not in the paper: a lead's or follower's reference at most pull_max ahead of x_traj
//    (a follower's, too: at 90 % loss on a figure-eight at 8 m/s the follow reference
//    pulled the leader up to the speed limit, 10 m/s, and into its follower at the
//    crossing); x_traj at most pull_max past the follow reference, which is
//    raised with that hold.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "convoy/control/bicycle_model.hpp"
#include "convoy/control/path.hpp"
#include "convoy/control/quadratic_cost.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

// What a truck knows of a neighbour (received over the link).
struct NeighbourState {
  State x = State::Zero();  // (px, py, yaw, v), world frame
  double steer = 0.0;       // current steering angle [rad]
  double s_hint = kNaN;      // its arc length on the path if it sent one [m], else NaN
  // The acceleration its prediction holds [m/s^2]: 0 (the paper's: its current speed),
  // or negative for a neighbour taken to be braking, held until it stands.
  double accel = 0.0;
};

struct ConvoyGains {
  // Defaults are config/controller.yaml's (the file is the truth; test_config checks that
  // ControllerParams{} equals what it loads), so code built on the defaults runs the
  // trucks' tuning, not another one.
  // Diagonals of the paper's weight matrices, on (px, py, yaw, v) and (accel, steer).
  State q_traj = State(1.0, 1.0, 0.5, 0.5);
  State q_terminal = State(2.0, 2.0, 1.0, 1.0);
  Control r = Control(0.1, 40.0);
  State q_lead = State(4.0, 4.0, 0.0, 0.2);
  State q_follow = State(2.0, 2.0, 0.0, 0.1);
  double lambda1 = 0.2;     // [s]
  double lambda2 = 0.5;     // [s]
  double k_min_gap = 2.0;   // K [m]
  double w_near = 2.0;      // [-]
  double w_far = 1.0;       // [-]
  double w_max = 10.0;      // cap on w_{i,j} [-], keeps the problem conditioned
  double dist_floor = 0.1;  // [m], lower bound of dist_{i,j} in w's denominator
  double projection_window = 15.0;  // [m], search window around a known arc length
  // How far a neighbour far from its place may pull the truck along the path [m]. A
  // lead's reference is never more than this ahead of the truck's own v_t reference;
  // x_traj never runs more than this past the follow reference, and the follow reference
  // is raised with that hold, up to x_traj. Without these, a neighbour far from its place (a
  // follower that stopped while cut off and is heard again 25 m behind) puts a reference
  // far along a curved path, the quadratic cost's optimum lies off the path toward it,
  // and the truck cuts across the curve or turns back; a truck that cannot reverse turns
  // round toward any point behind it. Bounded, it stops on its path to wait for a
  // follower far behind and catches up along it behind a lead far ahead.
  double pull_max = 3.0;

  // Exact, member by member: test_config holds the defaults to the file's values.
  bool operator==(const ConvoyGains&) const = default;
};

struct ConvoyInputs {
  State ego = State::Zero();
  double ego_s_hint = kNaN;  // ego's arc length at the last step, NaN if unknown
  std::optional<NeighbourState> lead;
  std::optional<NeighbourState> follow;
  double target_speed = 0.0;  // v_t [m/s]
};

// d_ref for the pair (front, rear), paper eq. for d^ref.
[[nodiscard]] double desired_gap(const ConvoyGains& g, double v_target, double v_rear,
                                 double v_front);
// w_{i,j} for the current distance and d_ref.
[[nodiscard]] double convoy_weight(const ConvoyGains& g, double dist, double d_ref);

enum class ReferenceStatus {
  kOk,
  kInvalidInput,  // non-finite ego/neighbour state, target speed or gains
  kPathUnusable,  // fewer than two points
};

template <int N>
struct ConvoyReferences {
  std::array<State, N + 1> traj{};
  std::array<State, N + 1> lead_pred{};    // predicted lead states
  std::array<State, N + 1> follow_pred{};  // predicted follower states
  std::array<State, N + 1> lead_ref{};     // x_ref(i-1, i)
  std::array<State, N + 1> follow_ref{};   // x_ref(i, i+1)
  std::array<double, N + 1> lead_pred_s{};
  std::array<double, N + 1> follow_pred_s{};
  bool has_lead = false;
  bool has_follow = false;
  double ego_s = 0.0;
  double d_ref_lead = 0.0;
  double d_ref_follow = 0.0;
  double w_lead = 0.0;
  double w_follow = 0.0;
};

namespace detail {
inline bool finite_neighbour(const std::optional<NeighbourState>& n) {
  return !n || (n->x.allFinite() && std::isfinite(n->steer) && std::isfinite(n->accel));
}
inline State path_state(const Path& path, double s, double v, double yaw_near) {
  const Vec2 p = path.point_at(s);
  // Unwrap the path heading next to yaw_near so the yaw error is the short way round.
  const double yaw = yaw_near + wrap_angle(path.heading_at(s) - yaw_near);
  return State(p.x(), p.y(), yaw, v);
}
}  // namespace detail

template <int N>
ReferenceStatus build_references(const Path& path, const ConvoyInputs& in, const ConvoyGains& g,
                                 const BicycleModel& model, ConvoyReferences<N>& out) {
  if (!in.ego.allFinite() || !std::isfinite(in.target_speed) ||
      !detail::finite_neighbour(in.lead) || !detail::finite_neighbour(in.follow)) {
    return ReferenceStatus::kInvalidInput;
  }
  if (!path.usable()) return ReferenceStatus::kPathUnusable;
  const double dt = model.dt();
  const double win = g.projection_window;
  const Vec2 ego_p = in.ego.head<2>();

  const PathProjection ego_proj = path.project(ego_p, in.ego_s_hint, win);
  if (!ego_proj.valid) return ReferenceStatus::kInvalidInput;
  out.ego_s = ego_proj.s;

  // Own path-tracking reference: advance along the path at the target speed.
  std::array<double, N + 1> traj_s;
  double yaw_prev = in.ego(kYaw);
  for (int k = 0; k <= N; ++k) {
    traj_s[k] = ego_proj.s + in.target_speed * dt * k;
    out.traj[k] = detail::path_state(path, traj_s[k], in.target_speed, yaw_prev);
    yaw_prev = out.traj[k](kYaw);
  }
  // Holds x_traj[k] at arc length `bound` (never behind the truck) with at most speed v.
  auto hold_traj = [&](int k, double bound, double v) {
    traj_s[k] = std::max(bound, ego_proj.s);
    out.traj[k] = detail::path_state(path, traj_s[k], std::min(out.traj[k](kV), v), out.traj[k](kYaw));
  };

  // Predicts a neighbour and places the reference d_ref behind (sign -1) or ahead (+1),
  // bounded as ConvoyGains::pull_max says.
  auto neighbour = [&](const NeighbourState& n, double d_ref, double sign,
                       std::array<State, N + 1>& pred, std::array<double, N + 1>& pred_s,
                       std::array<State, N + 1>& ref) {
    const Control hold(n.accel, n.steer);
    double s_hint = std::isfinite(n.s_hint) ? n.s_hint : ego_proj.s - sign * d_ref;
    double yaw_ref = in.ego(kYaw);
    pred[0] = n.x;
    // Consecutive predicted points are |v| dt apart, so after the first projection a
    // window of a few steps' travel is enough (and keeps the cost O(N), not O(N window)).
    const double chained_win = std::min(win, 1.0 + 3.0 * std::abs(n.x(kV)) * dt);
    for (int k = 0; k <= N; ++k) {
      if (k > 0) {
        // Braking ends at a standstill: never more than the speed left in one step.
        const Control u = hold(kAccel) < 0.0 ? Control(std::max(hold(kAccel), -std::max(0.0, pred[k - 1](kV)) / dt), hold(kSteer)) : hold;
        pred[k] = model.step(pred[k - 1], u);
      }
      const PathProjection pp = path.project(pred[k].template head<2>(), s_hint, k == 0 ? win : chained_win);
      pred_s[k] = pp.valid ? pp.s : s_hint;
      s_hint = pred_s[k];
      // traj_s is still the free v_t reference for the lead: its hold comes after.
      const double s_ref = sign < 0.0 ? std::min(pred_s[k] - d_ref, traj_s[k] + g.pull_max)
                                      : std::min(pred_s[k] + d_ref, traj_s[k] + g.pull_max);  // and below, after x_traj
      ref[k] = detail::path_state(path, s_ref, pred[k](kV), yaw_ref);
      yaw_ref = ref[k](kYaw);
    }
  };

  out.has_lead = in.lead.has_value();
  out.has_follow = in.follow.has_value();
  if (out.has_lead) {
    out.d_ref_lead = desired_gap(g, in.target_speed, in.ego(kV), in.lead->x(kV));
    const double dist = (in.lead->x.head<2>() - ego_p).norm();
    out.w_lead = convoy_weight(g, dist, out.d_ref_lead);
    neighbour(*in.lead, out.d_ref_lead, -1.0, out.lead_pred, out.lead_pred_s, out.lead_ref);
  } else {
    out.d_ref_lead = 0.0;
    out.w_lead = 0.0;
  }
  // A follower's own tracking reference never runs past the lead reference: behind a
  // slow or stuck truck it is held d_ref back and carries that truck's predicted speed,
  // instead of pulling through it at v_t.
  if (out.has_lead) {
    for (int k = 0; k <= N; ++k) {
      const double s_lead_ref = out.lead_pred_s[k] - out.d_ref_lead;
      if (traj_s[k] > s_lead_ref) hold_traj(k, s_lead_ref, out.lead_pred[k](kV));
    }
  }
  if (out.has_follow) {
    out.d_ref_follow = desired_gap(g, in.target_speed, in.follow->x(kV), in.ego(kV));
    const double dist = (in.follow->x.head<2>() - ego_p).norm();
    out.w_follow = convoy_weight(g, dist, out.d_ref_follow);
    neighbour(*in.follow, out.d_ref_follow, +1.0, out.follow_pred, out.follow_pred_s,
              out.follow_ref);
    // Not in the paper: a follower more than pull_max out of place is waited for.
    //  * x_traj runs at most pull_max past the follow reference, at the follower's speed
    //    where held (never behind the truck): at a standstill for a stopped follower.
    //  * The follow reference is raised by however far x_traj is held beyond that, up to
    //    x_traj itself. A point behind a truck that cannot reverse is one it turns round
    //    for: with x_traj held at the truck and the follow reference even 0.5 m behind
    //    it, the truck swerved 0.8 m off a 20 m circle toward a follower 25 m behind.
    //  Up to pull_max out of place the paper's references are untouched; both bounds
    //  grow continuously with the excess.
    for (int k = 0; k <= N; ++k) {
      const double s_ref = out.follow_pred_s[k] + out.d_ref_follow;
      const double excess = std::max(0.0, traj_s[k] - (s_ref + g.pull_max));
      if (excess > 0.0) hold_traj(k, s_ref + g.pull_max, out.follow_pred[k](kV));
      const double floor = traj_s[k] - std::max(0.0, g.pull_max - excess);
      if (s_ref < floor) {
        out.follow_ref[k] = detail::path_state(path, floor, out.follow_ref[k](kV), out.follow_ref[k](kYaw));
      }
    }
  } else {
    out.d_ref_follow = 0.0;
    out.w_follow = 0.0;
  }
  return ReferenceStatus::kOk;
}

// Collapses C_traj + C_convoy per step into (Q_T, y_T, Z_T) (Appendix A); the terminal
// step uses Q_f in place of Q and keeps the convoy terms (the paper's (Q_F, y_F, Z_F)).
template <int N>
void collapse_costs(const ConvoyReferences<N>& refs, const ConvoyGains& g,
                    std::array<QuadraticStateCost<kNx>, N + 1>& costs) {
  const StateMatrix Q = g.q_traj.asDiagonal();
  const StateMatrix Qf = g.q_terminal.asDiagonal();
  const StateMatrix Ql = (refs.w_lead * g.q_lead).asDiagonal();
  const StateMatrix Qfo = (refs.w_follow * g.q_follow).asDiagonal();
  for (int k = 0; k <= N; ++k) {
    QuadraticStateCost<kNx>& c = costs[k];
    c.set_zero();
    c.add_term(k == N ? Qf : Q, refs.traj[k]);
    if (refs.has_lead) c.add_term(Ql, refs.lead_ref[k]);
    if (refs.has_follow) c.add_term(Qfo, refs.follow_ref[k]);
  }
}

}  // namespace convoy::control
