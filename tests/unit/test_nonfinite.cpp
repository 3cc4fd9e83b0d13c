// NaN or Inf anywhere in the inputs: a clear status, never a non-finite control.
#include <cmath>
#include <limits>
#include <fstream>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include "convoy/config/controller_config.hpp"
#include "convoy/control/convoy_controller.hpp"

using namespace convoy::control;

namespace {

constexpr int N = 20;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfty = std::numeric_limits<double>::infinity();

std::unique_ptr<Path> straight_path() {
  auto p = std::make_unique<Path>();
  for (int i = 0; i <= 200; ++i) (void)p->append({0.5 * i, 0.0});
  return p;
}

ConvoyInputs nominal() {
  ConvoyInputs in;
  in.ego = State(20, 0.2, 0.0, 4.0);
  in.lead = NeighbourState{State(25, 0, 0, 4.0), 0.0, kNan};
  in.follow = NeighbourState{State(15, 0, 0, 4.0), 0.0, kNan};
  in.target_speed = 4.0;
  return in;
}

// The shipped tuning (the trucks' file, not struct defaults) at this test's horizon.
ControllerParams params() {
  ControllerParams p = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  p.horizon = N;
  return p;
}

void expect_safe(const ControllerOutput& out, const ControllerParams& p) {
  EXPECT_TRUE(out.u.allFinite());
  EXPECT_GE(out.u(kAccel), p.vehicle.accel_min);
  EXPECT_LE(out.u(kAccel), p.vehicle.accel_max);
  EXPECT_LE(std::abs(out.u(kSteer)), p.vehicle.steer_max);
}

}  // namespace

TEST(NonFinite, EveryStateFieldOfEveryTruck) {
  auto path = straight_path();
  const ControllerParams p = params();
  for (double bad : {kNan, kInfty, -kInfty}) {
    for (int who = 0; who < 3; ++who) {
      for (int field = 0; field < kNx + 2; ++field) {
        if (who == 0 && field == kNx + 1) continue;  // the ego has no held acceleration
        auto c = std::make_unique<ConvoyController<N>>(p);
        ASSERT_TRUE(c->solve(*path, nominal()).u_from_solver);
        const Control good_u = c->solver().first_control();
        ConvoyInputs in = nominal();
        State* x = who == 0 ? &in.ego : who == 1 ? &in.lead->x : &in.follow->x;
        if (field < kNx) {
          (*x)(field) = bad;
        } else if (who == 0) {
          in.target_speed = bad;
        } else if (field == kNx) {
          (who == 1 ? in.lead->steer : in.follow->steer) = bad;
        } else {
          (who == 1 ? in.lead->accel : in.follow->accel) = bad;  // the stale lead's braking
        }
        const ControllerOutput out = c->solve(*path, in);
        EXPECT_EQ(out.references, ReferenceStatus::kInvalidInput) << who << "/" << field;
        EXPECT_EQ(out.solve.status, SolveStatus::kInvalidInput);
        EXPECT_FALSE(out.u_from_solver);
        expect_safe(out, p);
        EXPECT_DOUBLE_EQ(out.u(kAccel), -p.fallback_decel);   // controlled brake
        EXPECT_DOUBLE_EQ(out.u(kSteer), good_u(kSteer));       // steering held
        for (const Control& u : c->solver().controls()) ASSERT_TRUE(u.allFinite());
      }
    }
  }
}

TEST(NonFinite, PathRejectsBadPointsAndAnEmptyPathIsReported) {
  Path path;
  EXPECT_EQ(path.append({kNan, 1.0}), AppendResult::kRejectedNonFinite);
  EXPECT_EQ(path.append({1.0, kInfty}), AppendResult::kRejectedNonFinite);
  const ControllerParams p = params();
  auto c = std::make_unique<ConvoyController<N>>(p);
  const ControllerOutput out = c->solve(path, nominal());
  EXPECT_EQ(out.references, ReferenceStatus::kPathUnusable);
  expect_safe(out, p);
}

TEST(NonFinite, SolverRefusesNonFiniteProblemDataAndKeepsItsSolution) {
  const ControllerParams p = params();
  auto s = std::make_unique<Ilqr<BicycleModel, N>>(BicycleModel(p.vehicle, p.dt));
  auto& prob = s->problem();
  prob.x0 = State(0, 0, 0, 3);
  for (auto& c : prob.state_cost) c.add_term(StateMatrix::Identity(), State(1, 0, 0, 3));
  prob.u_min = BicycleModel(p.vehicle, p.dt).control_min();
  prob.u_max = BicycleModel(p.vehicle, p.dt).control_max();
  ASSERT_TRUE(usable(s->solve().status));
  const auto before = s->controls();

  prob.state_cost[7].y(1) = kNan;  // e.g. a corrupted reference
  EXPECT_EQ(s->solve().status, SolveStatus::kInvalidInput);
  EXPECT_EQ(s->controls(), before);
  prob.state_cost[7].y(1) = 0.0;
  prob.R(0, 0) = kInfty;  // corrupted gain
  EXPECT_EQ(s->solve().status, SolveStatus::kInvalidInput);
  prob.R(0, 0) = 1.0;
  prob.u_max(kSteer) = kNan;
  EXPECT_EQ(s->solve().status, SolveStatus::kInvalidInput);
  EXPECT_EQ(s->controls(), before);
}

TEST(NonFinite, ConfigRefusesNanAndInf) {
  std::ifstream f(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string base = ss.str();
  for (const char* bad : {".nan", ".inf", "-.inf"}) {
    std::string text = base;
    const std::string key = "wheelbase_m: 0.33";
    text.replace(text.find(key), key.size(), std::string("wheelbase_m: ") + bad);
    EXPECT_THROW((void)convoy::config::parse_controller_config(text, "bad.yaml"),
                 convoy::config::ConfigError)
        << bad;
  }
}
