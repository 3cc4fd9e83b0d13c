#pragma once
// The truck's operating mode as an explicit state machine. Pure logic: time and every
// condition come in through ModeInputs, so tests drive it with injected time and the
// control task calls the same update() once per period.
//
//                                                       PLANNER: CONVOY with the local planner
//                                          path blocked ▲ │ path free   driving (Algorithm 1);
//                                                       │ ▼             it degrades as CONVOY does
//   INIT ──ego fresh──► WAIT_NEIGHBOURS ──expected neighbours fresh──► CONVOY
//                                 ▲                                    │  ▲
//                               reset      neighbour lost or untrusted │  │ all back and
//                                 │                    stack fallback  ▼  │ trusted, stack ok
//   SAFE_STOP (latched) ◄── guard trip, stop request, ego stale,     DEGRADED
//                           device link lost, pose jump, repeated solver failures (not from FAULT)
//   FAULT (latched for good) ◄── HAL fault, or no odometry within the init timeout
#include <cstdint>

namespace convoy::stack {

// Values are what a truck publishes (NeighbourState::mode): PLANNER came last, so the
// older values kept their numbers.
enum class RunMode : std::uint8_t { kInit, kWaitNeighbours, kConvoy, kDegraded, kSafeStop, kFault, kPlanner };
[[nodiscard]] const char* to_string(RunMode m);

enum class ModeReason : std::uint8_t {
  kNone,
  kEgoUp,           // odometry arrived
  kNeighboursUp,    // every expected neighbour is fresh
  kLeadLost,
  kFollowerLost,
  kStackFallback,   // the stack fell back this period (invalid input, failed solve)
  kRecovered,       // neighbours back and the stack solving again
  kEgoStale,        // odometry older than the timeout
  kSolverFailures,  // too many fallback periods in a row
  kStallGuard,      // the stall guard tripped
  kStopRequest,     // an operator or the process asked to stop
  kHalFault,
  kHalLinkLost,     // the motor controller's bus or status stream is gone
  kPoseJump,        // the pose estimate jumped
  kInitTimeout,     // no odometry within the init timeout
  kReset,           // explicit reset out of SAFE_STOP
  kLeadUntrusted,     // the LiDAR does not see the lead where it says it is
  kFollowerUntrusted, // ...nor the follower
  kPathBlocked,       // the convoy trajectory touches an obstacle: the local planner drives
  kPathFree,          // the convoy trajectory has been free for the hysteresis's checks
  kImpostor,          // another sender publishes as this truck (own_index): our state is contested
};
[[nodiscard]] const char* to_string(ModeReason r);

struct ModeInputs {
  double t = 0.0;             // [s], monotonic
  bool ego_fresh = false;     // odometry newer than the ego timeout
  bool hal_fault = false;     // a device reports a fault of its own
  bool hal_link_lost = false; // a device's link is down (bus off, no status)
  bool pose_jump = false;     // the odometry's pose estimate jumped this period
  bool lead_expected = false;    // this truck has a truck i-1
  bool lead_fresh = false;
  bool follow_expected = false;  // this truck has a truck i+1
  bool follow_fresh = false;
  bool lead_untrusted = false;    // perception's LiDAR check disagrees with the lead's claims
  bool follow_untrusted = false;
  bool stack_fallback = false;   // the last stack step fell back
  bool planner_active = false;   // the last stack step's local planner drove (Algorithm 1)
  bool guard_tripped = false;
  bool stop_request = false;
  bool reset_request = false;
  bool impostor = false;         // another sender speaks for this truck (its samples rejected as own_index)
};

struct ModeParams {
  double init_timeout_s = 5.0;   // INIT without odometry this long is a FAULT
  int fallbacks_to_stop = 25;    // consecutive fallback periods that latch SAFE_STOP
};

class ModeMachine {
 public:
  explicit ModeMachine(const ModeParams& p) : params_(p) {}

  // One evaluation; returns the mode now in effect.
  RunMode update(const ModeInputs& in);

  [[nodiscard]] RunMode mode() const { return mode_; }
  [[nodiscard]] ModeReason reason() const { return reason_; }  // of the last transition
  [[nodiscard]] double since() const { return since_; }        // time of the last transition [s]
  [[nodiscard]] std::uint32_t transitions() const { return transitions_; }

 private:
  void go(RunMode m, ModeReason r, double t);

  ModeParams params_;
  RunMode mode_ = RunMode::kInit;
  ModeReason reason_ = ModeReason::kNone;
  double since_ = -1.0;  // set by the first update
  int fallbacks_in_a_row_ = 0;
  std::uint32_t transitions_ = 0;
};

}  // namespace convoy::stack
