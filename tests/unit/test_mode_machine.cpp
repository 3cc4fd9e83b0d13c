// The mode state machine driven with injected time.
#include <gtest/gtest.h>

#include "convoy/stack/mode_machine.hpp"

namespace {

using convoy::stack::ModeInputs;
using convoy::stack::ModeMachine;
using convoy::stack::ModeParams;
using convoy::stack::ModeReason;
using convoy::stack::RunMode;

// A middle truck with both neighbours, everything healthy.
ModeInputs healthy(double t) {
  ModeInputs in;
  in.t = t;
  in.ego_fresh = true;
  in.lead_expected = in.follow_expected = true;
  in.lead_fresh = in.follow_fresh = true;
  return in;
}

TEST(ModeMachine, StartsInInitAndWaitsForNeighbours) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  in.ego_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kInit);
  in.t = 0.02;
  in.ego_fresh = true;
  in.lead_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
  EXPECT_EQ(m.reason(), ModeReason::kEgoUp);
  in.t = 0.04;
  in.lead_fresh = true;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.reason(), ModeReason::kNeighboursUp);
  EXPECT_DOUBLE_EQ(m.since(), 0.04);
}

// The LiDAR check (perception::NeighbourCheck) calls a fresh neighbour untrusted: the
// truck degrades with that reason, not "lost", and comes back once it is trusted again.
TEST(ModeMachine, AnUntrustedNeighbourDegradesWithItsOwnReasonAndRecovers) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  in.t = 0.02;
  in.lead_untrusted = true;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  EXPECT_EQ(m.reason(), ModeReason::kLeadUntrusted);
  EXPECT_STREQ(to_string(m.reason()), "lead_untrusted");
  in.t = 0.04;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);  // still untrusted
  in.t = 0.06;
  in.lead_untrusted = false;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.reason(), ModeReason::kRecovered);
  in.t = 0.08;
  in.follow_untrusted = true;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  EXPECT_EQ(m.reason(), ModeReason::kFollowerUntrusted);
  // A neighbour that is both silent and untrusted is lost: silence is the stronger fact.
  ModeMachine m2(ModeParams{});
  in = healthy(0.0);
  EXPECT_EQ(m2.update(in), RunMode::kConvoy);
  in.t = 0.02;
  in.lead_fresh = false;
  in.lead_untrusted = true;
  EXPECT_EQ(m2.update(in), RunMode::kDegraded);
  EXPECT_EQ(m2.reason(), ModeReason::kLeadLost);
}

TEST(ModeMachine, AnUntrustedNeighbourKeepsATruckWaiting) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  in.follow_untrusted = true;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
  in.t = 0.02;
  in.follow_untrusted = false;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
}

TEST(ModeMachine, ALoneTruckGoesStraightToConvoy) {
  ModeMachine m(ModeParams{});
  ModeInputs in;
  in.t = 0.0;
  in.ego_fresh = true;  // no neighbours expected
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
}

TEST(ModeMachine, NoOdometryWithinTheInitTimeoutIsAFault) {
  ModeParams p;
  p.init_timeout_s = 2.0;
  ModeMachine m(p);
  ModeInputs in = healthy(10.0);
  in.ego_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kInit);
  in.t = 11.9;
  EXPECT_EQ(m.update(in), RunMode::kInit);
  in.t = 12.1;
  EXPECT_EQ(m.update(in), RunMode::kFault);
  EXPECT_EQ(m.reason(), ModeReason::kInitTimeout);
  in = healthy(13.0);
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kFault);  // FAULT does not reset
}

TEST(ModeMachine, NeighbourLossDegradesAndReturnRejoins) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ModeInputs in = healthy(1.0);
  in.follow_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  EXPECT_EQ(m.reason(), ModeReason::kFollowerLost);
  in = healthy(2.0);
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.reason(), ModeReason::kRecovered);
  in = healthy(3.0);
  in.lead_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  EXPECT_EQ(m.reason(), ModeReason::kLeadLost);
}

TEST(ModeMachine, SafeStopLatchesUntilAnExplicitResetOnceTheCauseIsGone) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ModeInputs in = healthy(1.0);
  in.guard_tripped = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  EXPECT_EQ(m.reason(), ModeReason::kStallGuard);
  // The cause goes away: still latched.
  for (double t = 1.02; t < 3.0; t += 0.02) EXPECT_EQ(m.update(healthy(t)), RunMode::kSafeStop);
  // A reset while the guard is still tripped is refused.
  in = healthy(3.0);
  in.guard_tripped = true;
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  // A reset with the cause gone goes back through WAIT_NEIGHBOURS.
  in.guard_tripped = false;
  in.t = 3.02;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
  EXPECT_EQ(m.reason(), ModeReason::kReset);
  EXPECT_EQ(m.update(healthy(3.04)), RunMode::kConvoy);
}

TEST(ModeMachine, StaleOdometryAndRepeatedFallbacksLatchSafeStop) {
  ModeParams p;
  p.fallbacks_to_stop = 3;
  {
    ModeMachine m(p);
    m.update(healthy(0.0));
    ModeInputs in = healthy(0.5);
    in.ego_fresh = false;
    EXPECT_EQ(m.update(in), RunMode::kSafeStop);
    EXPECT_EQ(m.reason(), ModeReason::kEgoStale);
  }
  ModeMachine m(p);
  m.update(healthy(0.0));
  ModeInputs in = healthy(0.02);
  in.stack_fallback = true;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);  // one fallback: degraded
  EXPECT_EQ(m.reason(), ModeReason::kStackFallback);
  in.t = 0.04;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  in.t = 0.06;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);  // the third in a row latches
  EXPECT_EQ(m.reason(), ModeReason::kSolverFailures);
}

TEST(ModeMachine, StopRequestAndHalFault) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ModeInputs in = healthy(1.0);
  in.stop_request = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  EXPECT_EQ(m.reason(), ModeReason::kStopRequest);
  in.hal_fault = true;
  in.t = 1.1;
  EXPECT_EQ(m.update(in), RunMode::kFault);  // a fault overrides even SAFE_STOP
  EXPECT_EQ(m.transitions(), 4u);  // INIT -> WAIT_NEIGHBOURS -> CONVOY in one update, then two
}

}  // namespace

namespace {

// A lost link to a device (bus off, no status) stops the truck, but it is not for good:
// once the link is back, an operator's reset leaves SAFE_STOP; before, it does not.
TEST(ModeMachine, HalLinkLostStopsAndAResetLeavesOnlyOnceTheLinkIsBack) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ModeInputs in = healthy(1.0);
  in.hal_link_lost = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  EXPECT_EQ(m.reason(), ModeReason::kHalLinkLost);
  in.t = 1.1;
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);  // still lost: the reset is refused
  in.t = 1.2;
  in.hal_link_lost = false;
  in.reset_request = false;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);  // back, but latched until a reset
  in.t = 1.3;
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
  EXPECT_EQ(m.reason(), ModeReason::kReset);
}

}  // namespace

namespace {

TEST(ModeMachine, APoseJumpLatchesSafeStopUntilAReset) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ModeInputs in = healthy(1.0);
  in.pose_jump = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  EXPECT_EQ(m.reason(), ModeReason::kPoseJump);
  in.pose_jump = false;  // reported once
  in.t = 1.1;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);  // latched
  in.t = 1.2;
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
}

// Someone else publishing as this truck stops it, latched; a reset waits until it is gone.
TEST(ModeMachine, AnImpostorStopsTheTruckUntilItIsGoneAndAReset) {
  ModeMachine m(ModeParams{});
  m.update(healthy(0.0));
  ASSERT_EQ(m.update(healthy(0.1)), RunMode::kConvoy);
  ModeInputs in = healthy(1.0);
  in.impostor = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  EXPECT_EQ(m.reason(), ModeReason::kImpostor);
  EXPECT_STREQ(to_string(ModeReason::kImpostor), "impostor");
  in.t = 1.1;
  in.reset_request = true;
  EXPECT_EQ(m.update(in), RunMode::kSafeStop) << "not while it still speaks";
  in.impostor = false;
  in.t = 1.2;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
}

}  // namespace

// --- PLANNER: CONVOY with the local planner driving (Algorithm 1) -----------------------

namespace {

TEST(ModeMachinePlanner, ConvoyToPlannerWhenBlockedAndBackWhenFree) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  ASSERT_EQ(m.update(in), RunMode::kConvoy);
  in.t = 0.02;
  in.planner_active = true;
  EXPECT_EQ(m.update(in), RunMode::kPlanner);
  EXPECT_EQ(m.reason(), ModeReason::kPathBlocked);
  EXPECT_DOUBLE_EQ(m.since(), 0.02);
  in.t = 0.04;
  EXPECT_EQ(m.update(in), RunMode::kPlanner);  // stays while the planner drives
  EXPECT_DOUBLE_EQ(m.since(), 0.02);
  in.t = 0.06;
  in.planner_active = false;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.reason(), ModeReason::kPathFree);
  EXPECT_DOUBLE_EQ(m.since(), 0.06);
  in.t = 0.08;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.transitions(), 4u);  // INIT -> WAIT -> CONVOY, -> PLANNER, -> CONVOY
}

TEST(ModeMachinePlanner, ALostLeadInPlannerDegradesAndRecoversIntoWhicheverDrives) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  m.update(in);
  in.t = 0.02;
  in.planner_active = true;
  ASSERT_EQ(m.update(in), RunMode::kPlanner);
  in.t = 0.04;
  in.lead_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  EXPECT_EQ(m.reason(), ModeReason::kLeadLost);
  // Back while the planner still drives: PLANNER, not CONVOY.
  in.t = 0.06;
  in.lead_fresh = true;
  EXPECT_EQ(m.update(in), RunMode::kPlanner);
  EXPECT_EQ(m.reason(), ModeReason::kRecovered);
  // Lost again, and back once the path has cleared: CONVOY.
  in.t = 0.08;
  in.lead_fresh = false;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);
  in.t = 0.10;
  in.planner_active = false;
  EXPECT_EQ(m.update(in), RunMode::kDegraded);  // still lost
  in.t = 0.12;
  in.lead_fresh = true;
  EXPECT_EQ(m.update(in), RunMode::kConvoy);
  EXPECT_EQ(m.reason(), ModeReason::kRecovered);
}

TEST(ModeMachinePlanner, PlannerDegradesLikeConvoyAndStopsLikeIt) {
  // An untrusted follower, a stack fallback, a stall: from PLANNER as from CONVOY.
  auto in_planner = [](ModeMachine& m) {
    ModeInputs in = healthy(0.0);
    m.update(in);
    in.t = 0.02;
    in.planner_active = true;
    EXPECT_EQ(m.update(in), RunMode::kPlanner);
    in.t = 0.04;
    return in;
  };
  {
    ModeMachine m(ModeParams{});
    ModeInputs in = in_planner(m);
    in.follow_untrusted = true;
    EXPECT_EQ(m.update(in), RunMode::kDegraded);
    EXPECT_EQ(m.reason(), ModeReason::kFollowerUntrusted);
  }
  {
    ModeMachine m(ModeParams{});
    ModeInputs in = in_planner(m);
    in.stack_fallback = true;
    EXPECT_EQ(m.update(in), RunMode::kDegraded);
    EXPECT_EQ(m.reason(), ModeReason::kStackFallback);
  }
  {
    ModeMachine m(ModeParams{});
    ModeInputs in = in_planner(m);
    in.guard_tripped = true;
    EXPECT_EQ(m.update(in), RunMode::kSafeStop);
    EXPECT_EQ(m.reason(), ModeReason::kStallGuard);
    // planner_active does not lead out of the latched stop.
    in.guard_tripped = false;
    in.t = 0.06;
    EXPECT_EQ(m.update(in), RunMode::kSafeStop);
  }
}

// The planner is no way into CONVOY: a truck still waiting for its neighbours keeps waiting.
TEST(ModeMachinePlanner, PlannerActiveDoesNotSkipWaitingForNeighbours) {
  ModeMachine m(ModeParams{});
  ModeInputs in = healthy(0.0);
  in.lead_fresh = false;
  in.planner_active = true;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
  in.t = 0.02;
  EXPECT_EQ(m.update(in), RunMode::kWaitNeighbours);
}

TEST(ModeMachinePlanner, NamesAndPublishedValue) {
  EXPECT_STREQ(to_string(RunMode::kPlanner), "PLANNER");
  EXPECT_STREQ(to_string(ModeReason::kPathBlocked), "path_blocked");
  EXPECT_STREQ(to_string(ModeReason::kPathFree), "path_free");
  // NeighbourState::mode carries the number: PLANNER came last, the older values kept theirs.
  EXPECT_EQ(static_cast<int>(RunMode::kPlanner), 6);
  EXPECT_EQ(static_cast<int>(RunMode::kFault), 5);
  EXPECT_EQ(static_cast<int>(RunMode::kConvoy), 2);
}

}  // namespace
