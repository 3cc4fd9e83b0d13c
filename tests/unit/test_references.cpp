// Reference geometry of the convoy cost (paper section 4.2).
#include <algorithm>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "circle_path.hpp"
#include "convoy/control/convoy_references.hpp"

using namespace convoy::control;

namespace {

constexpr int N = 20;
constexpr double kR = convoy::testing::kCircleR;

std::unique_ptr<Path> circle_path() { return convoy::testing::circle_path(1200); }
using convoy::testing::on_circle;

}  // namespace

TEST(ConvoyReferences, DesiredGapAndWeightsFollowThePaper) {
  ConvoyGains g;
  g.lambda1 = 0.3;
  g.lambda2 = 0.5;
  g.k_min_gap = 2.0;
  EXPECT_DOUBLE_EQ(desired_gap(g, 6.0, 6.5, 6.0), 0.3 * 6.0 + 0.5 * 0.5 + 2.0);
  EXPECT_DOUBLE_EQ(desired_gap(g, 6.0, 2.0, 8.0), 2.0);  // never below K
  g.w_near = 2.0;
  g.w_far = 1.5;
  g.w_max = 100.0;
  EXPECT_DOUBLE_EQ(convoy_weight(g, 8.0, 4.0), 1.0 + 1.5 * (8.0 - 4.0) / 8.0);
  EXPECT_DOUBLE_EQ(convoy_weight(g, 2.0, 4.0), 1.0 + 2.0 * (4.0 - 2.0) / 2.0);
  EXPECT_DOUBLE_EQ(convoy_weight(g, 4.0, 4.0), 1.0);
  g.w_max = 3.0;
  EXPECT_DOUBLE_EQ(convoy_weight(g, 0.0, 4.0), 3.0);  // capped, finite at zero distance
}

TEST(ConvoyReferences, LeadAndFollowReferencesAreDrefAlongTheCurvedPath) {
  auto path = circle_path();
  ConvoyGains g;
  g.pull_max = 100.0;  // the paper's geometry, unclamped (the clamp has its own test)
  const VehicleParams vp;
  const BicycleModel model(vp, 0.05);
  ConvoyInputs in;
  in.target_speed = 5.0;
  const NeighbourState ego = on_circle(*path, 30.0, 4.5, vp.wheelbase_m);
  in.ego = ego.x;
  in.lead = on_circle(*path, 38.0, 5.0, vp.wheelbase_m);
  in.follow = on_circle(*path, 24.0, 4.0, vp.wheelbase_m);

  auto refs = std::make_unique<ConvoyReferences<N>>();
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  ASSERT_TRUE(refs->has_lead);
  ASSERT_TRUE(refs->has_follow);
  EXPECT_DOUBLE_EQ(refs->d_ref_lead, g.lambda1 * 5.0 + g.lambda2 * (4.5 - 5.0) + g.k_min_gap);
  EXPECT_DOUBLE_EQ(refs->d_ref_follow, g.lambda1 * 5.0 + g.lambda2 * (4.0 - 4.5) + g.k_min_gap);
  EXPECT_NEAR(refs->ego_s, 30.0, 1e-6);

  for (int k = 0; k <= N; ++k) {
    // The prediction drives the kinematic circle of its held steering and speed...
    EXPECT_NEAR(refs->lead_pred_s[k], 38.0 + 5.0 * 0.05 * k, 2e-2) << k;
    EXPECT_NEAR(refs->follow_pred_s[k], 24.0 + 4.0 * 0.05 * k, 2e-2) << k;
    // ...and the references lie on the path, d_ref behind / ahead along the arc.
    const Vec2 lr = refs->lead_ref[k].head<2>();
    const Vec2 fr = refs->follow_ref[k].head<2>();
    EXPECT_NEAR(lr.norm(), kR, 1e-3);
    EXPECT_NEAR(fr.norm(), kR, 1e-3);
    EXPECT_NEAR(refs->lead_pred_s[k] - path->project(lr).s, refs->d_ref_lead, 1e-9) << k;
    EXPECT_NEAR(path->project(fr).s - refs->follow_pred_s[k], refs->d_ref_follow, 1e-9) << k;
    // Arc, not chord: the straight distance is shorter than d_ref on a curve.
    EXPECT_LT((refs->lead_pred[k].head<2>() - lr).norm(), refs->d_ref_lead);
    EXPECT_NEAR(refs->lead_ref[k](kV), 5.0, 1e-12);
    // Own tracking reference advances at the target speed.
    EXPECT_NEAR(path->project(refs->traj[k].head<2>()).s, 30.0 + 5.0 * 0.05 * k, 1e-6);
  }
}

// A follower's reference is never behind the truck, and neither a lead's nor a
// follower's more than pull_max ahead of the truck's own v_t reference; the speeds stay
// the neighbours'.
TEST(ConvoyReferences, NeighbourReferencesStayWithinPullMaxOfTheTruck) {
  auto path = circle_path();
  ConvoyGains g;
  g.pull_max = 3.0;
  const VehicleParams vp;
  const BicycleModel model(vp, 0.05);
  ConvoyInputs in;
  in.target_speed = 5.0;
  in.ego = on_circle(*path, 50.0, 5.0, vp.wheelbase_m).x;
  in.lead = on_circle(*path, 80.0, 5.0, vp.wheelbase_m);    // 30 m ahead
  in.follow = on_circle(*path, 25.0, 0.0, vp.wheelbase_m);  // stopped 25 m behind
  auto refs = std::make_unique<ConvoyReferences<N>>();
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  for (int k = 0; k <= N; ++k) {
    EXPECT_NEAR(path->project(refs->follow_ref[k].head<2>()).s, 50.0, 1e-6) << k;
    EXPECT_NEAR(refs->follow_ref[k](kV), 0.0, 1e-12) << k;
    EXPECT_NEAR(path->project(refs->lead_ref[k].head<2>()).s, 50.0 + 5.0 * 0.05 * k + 3.0, 1e-6) << k;
    EXPECT_NEAR(refs->lead_ref[k](kV), 5.0, 1e-12) << k;
  }
  // x_traj waits for the stopped follower: held where the truck is, at its speed 0.
  for (int k = 0; k <= N; ++k) {
    EXPECT_NEAR(path->project(refs->traj[k].head<2>()).s, 50.0, 1e-6) << k;
    EXPECT_NEAR(refs->traj[k](kV), 0.0, 1e-12) << k;
  }
  // A follower 5 m behind its place (d_ref + pull_max = 5.75 m back at 50 - 10.75):
  // x_traj runs at v_t until pull_max past the follow reference, then at its speed.
  in.lead.reset();
  in.follow = on_circle(*path, 50.0 - 10.75, 2.0, vp.wheelbase_m);
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  for (int k = 0; k <= N; ++k) {
    const double free_s = 50.0 + 5.0 * 0.05 * k;
    const double bound = refs->follow_pred_s[k] + refs->d_ref_follow + 3.0;
    EXPECT_NEAR(path->project(refs->traj[k].head<2>()).s, std::max(std::min(free_s, bound), 50.0), 1e-6) << k;
    EXPECT_NEAR(refs->traj[k](kV), free_s > bound ? 2.0 : 5.0, 1e-12) << k;
    // x_traj held more than pull_max beyond the bound: the follow reference is raised to
    // it, never left behind a truck that cannot reverse.
    ASSERT_GE(free_s - bound, 3.0) << k;
    EXPECT_NEAR(path->project(refs->follow_ref[k].head<2>()).s, path->project(refs->traj[k].head<2>()).s, 1e-6) << k;
  }
  // 1 m beyond the bound, the follow reference may lie only pull_max - 1 behind x_traj
  // (continuous between the paper's references and the hold).
  in.follow = on_circle(*path, 50.0 - 3.0 - 4.0, 5.0, vp.wheelbase_m);  // d_ref 3: 4 m out of place
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  ASSERT_NEAR(refs->d_ref_follow, 3.0, 1e-12);
  EXPECT_NEAR(path->project(refs->traj[0].head<2>()).s, 50.0, 1e-6);  // bound at 49: held at the truck
  EXPECT_NEAR(path->project(refs->follow_ref[0].head<2>()).s, 50.0 - 2.0, 1e-6);  // 46, raised by 1 + 1
  // A follower placed ahead of the truck (as a stale report's prediction can be, the
  // heavy-loss case): its reference pulls no more than pull_max ahead of x_traj, as a
  // lead's does.
  in.lead.reset();
  in.follow = on_circle(*path, 70.0, 5.0, vp.wheelbase_m);  // 20 m ahead of the truck
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  for (int k = 0; k <= N; ++k) {
    EXPECT_NEAR(path->project(refs->follow_ref[k].head<2>()).s, 50.0 + 5.0 * 0.05 * k + 3.0, 1e-6) << k;
    EXPECT_NEAR(refs->follow_ref[k](kV), 5.0, 1e-12) << k;
  }
  // Within pull_max, the paper's references are untouched.
  in.lead = on_circle(*path, 54.0, 5.0, vp.wheelbase_m);
  in.follow = on_circle(*path, 46.5, 5.0, vp.wheelbase_m);
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  EXPECT_NEAR(path->project(refs->lead_ref[0].head<2>()).s, 54.0 - refs->d_ref_lead, 1e-6);
  EXPECT_NEAR(path->project(refs->follow_ref[0].head<2>()).s, 46.5 + refs->d_ref_follow, 1e-6);
}

TEST(ConvoyReferences, TrackingReferenceWaitsBehindAStoppedLead) {
  auto path = circle_path();
  ConvoyGains g;
  const BicycleModel model(VehicleParams{}, 0.05);
  ConvoyInputs in;
  in.target_speed = 5.0;
  in.ego = on_circle(*path, 30.0, 0.0, 0.33).x;
  in.lead = on_circle(*path, 34.0, 0.0, 0.33);  // stopped 4 m ahead
  auto refs = std::make_unique<ConvoyReferences<N>>();
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  const double hold = 34.0 - refs->d_ref_lead;
  for (int k = 0; k <= N; ++k) {
    const double s = path->project(refs->traj[k].head<2>()).s;
    EXPECT_LE(s, hold + 1e-6) << k;
    if (30.0 + 5.0 * 0.05 * k > hold) {
      EXPECT_NEAR(s, hold, 1e-6) << k;
      EXPECT_NEAR(refs->traj[k](kV), 0.0, 1e-9) << k;  // the lead's speed
    } else {
      EXPECT_NEAR(refs->traj[k](kV), 5.0, 1e-12) << k;
    }
  }
}

TEST(ConvoyReferences, MissingNeighboursDropTheirTerms) {
  auto path = circle_path();
  ConvoyGains g;
  const BicycleModel model(VehicleParams{}, 0.05);
  ConvoyInputs in;
  in.target_speed = 5.0;
  in.ego = on_circle(*path, 30.0, 5.0, 0.33).x;
  in.follow = on_circle(*path, 24.0, 5.0, 0.33);  // first truck: follower only

  auto refs = std::make_unique<ConvoyReferences<N>>();
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  EXPECT_FALSE(refs->has_lead);
  EXPECT_TRUE(refs->has_follow);
  std::array<QuadraticStateCost<kNx>, N + 1> costs;
  collapse_costs(*refs, g, costs);
  const StateMatrix Qexp = StateMatrix(g.q_traj.asDiagonal()) +
                           refs->w_follow * StateMatrix(g.q_follow.asDiagonal());
  EXPECT_TRUE(costs[3].Q.isApprox(Qexp));

  in.follow.reset();  // alone: path tracking only
  ASSERT_EQ(build_references(*path, in, g, model, *refs), ReferenceStatus::kOk);
  collapse_costs(*refs, g, costs);
  EXPECT_TRUE(costs[3].Q.isApprox(StateMatrix(g.q_traj.asDiagonal())));
  EXPECT_TRUE(costs[N].Q.isApprox(StateMatrix(g.q_terminal.asDiagonal())));
  EXPECT_NEAR(costs[5].value(refs->traj[5]), 0.0, 1e-9);  // zero at its reference
}

TEST(ConvoyReferences, YawReferenceIsUnwrappedNextToTheTruck) {
  auto path = circle_path();
  const BicycleModel model(VehicleParams{}, 0.05);
  ConvoyInputs in;
  in.target_speed = 5.0;
  // On the circle near s = pi r the heading passes +-pi; a truck whose yaw has been
  // integrated to 3 pi must get references near 3 pi, not near pi or -pi.
  const double s = std::numbers::pi / 2 * kR;
  in.ego = on_circle(*path, s, 5.0, 0.33).x;
  in.ego(kYaw) += 2 * std::numbers::pi;
  auto refs = std::make_unique<ConvoyReferences<N>>();
  ASSERT_EQ(build_references(*path, in, ConvoyGains{}, model, *refs), ReferenceStatus::kOk);
  for (int k = 0; k <= N; ++k) {
    EXPECT_NEAR(refs->traj[k](kYaw), in.ego(kYaw) + 5.0 * 0.05 * k / kR, 1e-2) << k;
  }
}
