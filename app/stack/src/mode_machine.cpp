#include "convoy/stack/mode_machine.hpp"

namespace convoy::stack {

const char* to_string(RunMode m) {
  switch (m) {
    case RunMode::kInit: return "INIT";
    case RunMode::kWaitNeighbours: return "WAIT_NEIGHBOURS";
    case RunMode::kConvoy: return "CONVOY";
    case RunMode::kDegraded: return "DEGRADED";
    case RunMode::kSafeStop: return "SAFE_STOP";
    case RunMode::kFault: return "FAULT";
    case RunMode::kPlanner: return "PLANNER";
  }
  return "UNKNOWN";
}

const char* to_string(ModeReason r) {
  switch (r) {
    case ModeReason::kNone: return "none";
    case ModeReason::kEgoUp: return "ego_up";
    case ModeReason::kNeighboursUp: return "neighbours_up";
    case ModeReason::kLeadLost: return "lead_lost";
    case ModeReason::kFollowerLost: return "follower_lost";
    case ModeReason::kStackFallback: return "stack_fallback";
    case ModeReason::kRecovered: return "recovered";
    case ModeReason::kEgoStale: return "ego_stale";
    case ModeReason::kSolverFailures: return "solver_failures";
    case ModeReason::kStallGuard: return "stall_guard";
    case ModeReason::kStopRequest: return "stop_request";
    case ModeReason::kHalFault: return "hal_fault";
    case ModeReason::kHalLinkLost: return "hal_link_lost";
    case ModeReason::kPoseJump: return "pose_jump";
    case ModeReason::kInitTimeout: return "init_timeout";
    case ModeReason::kReset: return "reset";
    case ModeReason::kLeadUntrusted: return "lead_untrusted";
    case ModeReason::kFollowerUntrusted: return "follower_untrusted";
    case ModeReason::kImpostor: return "impostor";
    case ModeReason::kPathBlocked: return "path_blocked";
    case ModeReason::kPathFree: return "path_free";
  }
  return "unknown";
}

void ModeMachine::go(RunMode m, ModeReason r, double t) {
  if (m == mode_) return;
  mode_ = m;
  reason_ = r;
  since_ = t;
  ++transitions_;
}

RunMode ModeMachine::update(const ModeInputs& in) {
  if (since_ < 0.0) since_ = in.t;
  fallbacks_in_a_row_ = in.stack_fallback ? fallbacks_in_a_row_ + 1 : 0;

  if (mode_ == RunMode::kFault) return mode_;  // only a restart leaves FAULT
  if (in.hal_fault) {
    go(RunMode::kFault, ModeReason::kHalFault, in.t);
    return mode_;
  }
  if (mode_ == RunMode::kInit && !in.ego_fresh && in.t - since_ > params_.init_timeout_s) {
    go(RunMode::kFault, ModeReason::kInitTimeout, in.t);
    return mode_;
  }

  if (mode_ == RunMode::kSafeStop) {
    // Latched: leaves only on an explicit reset, and only once the cause is gone.
    if (in.reset_request && !in.guard_tripped && !in.stop_request && !in.hal_link_lost && !in.impostor &&
        in.ego_fresh) {
      fallbacks_in_a_row_ = 0;
      go(RunMode::kWaitNeighbours, ModeReason::kReset, in.t);
    }
    return mode_;
  }

  if (in.guard_tripped) {
    go(RunMode::kSafeStop, ModeReason::kStallGuard, in.t);
    return mode_;
  }
  if (in.stop_request) {
    go(RunMode::kSafeStop, ModeReason::kStopRequest, in.t);
    return mode_;
  }
  if (in.hal_link_lost) {
    go(RunMode::kSafeStop, ModeReason::kHalLinkLost, in.t);
    return mode_;
  }
  if (in.pose_jump) {
    go(RunMode::kSafeStop, ModeReason::kPoseJump, in.t);
    return mode_;
  }
  // Someone else publishes as this truck: our neighbours cannot tell which of the two is
  // us, and may be following the other. Stop, latched, until it is gone and reset.
  if (in.impostor) {
    go(RunMode::kSafeStop, ModeReason::kImpostor, in.t);
    return mode_;
  }
  if (mode_ != RunMode::kInit && !in.ego_fresh) {
    go(RunMode::kSafeStop, ModeReason::kEgoStale, in.t);
    return mode_;
  }
  if (fallbacks_in_a_row_ >= params_.fallbacks_to_stop) {
    go(RunMode::kSafeStop, ModeReason::kSolverFailures, in.t);
    return mode_;
  }

  const bool lead_ok = !in.lead_expected || (in.lead_fresh && !in.lead_untrusted);
  const bool follow_ok = !in.follow_expected || (in.follow_fresh && !in.follow_untrusted);
  switch (mode_) {
    case RunMode::kInit:
      if (in.ego_fresh) go(RunMode::kWaitNeighbours, ModeReason::kEgoUp, in.t);
      // A truck without neighbours to wait for goes straight on.
      if (mode_ == RunMode::kWaitNeighbours && lead_ok && follow_ok)
        go(RunMode::kConvoy, ModeReason::kNeighboursUp, in.t);
      break;
    case RunMode::kWaitNeighbours:
      if (lead_ok && follow_ok) go(RunMode::kConvoy, ModeReason::kNeighboursUp, in.t);
      break;
    case RunMode::kConvoy:
    case RunMode::kPlanner:
      // PLANNER is CONVOY with the local planner driving: it degrades the same way.
      if (!lead_ok) {
        go(RunMode::kDegraded, in.lead_fresh ? ModeReason::kLeadUntrusted : ModeReason::kLeadLost, in.t);
      } else if (!follow_ok) {
        go(RunMode::kDegraded, in.follow_fresh ? ModeReason::kFollowerUntrusted : ModeReason::kFollowerLost, in.t);
      } else if (in.stack_fallback) {
        go(RunMode::kDegraded, ModeReason::kStackFallback, in.t);
      } else if (mode_ == RunMode::kConvoy && in.planner_active) {
        go(RunMode::kPlanner, ModeReason::kPathBlocked, in.t);
      } else if (mode_ == RunMode::kPlanner && !in.planner_active) {
        go(RunMode::kConvoy, ModeReason::kPathFree, in.t);
      }
      break;
    case RunMode::kDegraded:
      // Recovered into whichever of the two is driving.
      if (lead_ok && follow_ok && !in.stack_fallback)
        go(in.planner_active ? RunMode::kPlanner : RunMode::kConvoy, ModeReason::kRecovered, in.t);
      break;
    case RunMode::kSafeStop:
    case RunMode::kFault:
      break;
  }
  return mode_;
}

}  // namespace convoy::stack
