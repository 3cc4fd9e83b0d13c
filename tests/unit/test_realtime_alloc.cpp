// Real-time property: a warm-started convoy solve makes no heap allocation.
// The counter first proves it catches allocations of both families (new and malloc),
// so a passing test cannot be vacuous.
#include <cstdlib>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "convoy/config/controller_config.hpp"
#include "convoy/control/convoy_controller.hpp"

using namespace convoy::control;
using convoy::testing::AllocCounter;

namespace {

// Keeps the optimiser from removing an allocation whose result is unused.
void escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }

template <int N>
void solve_many_without_allocating(ControllerParams p) {
  p.horizon = N;
  auto path = std::make_unique<Path>();
  for (int i = 0; i < 2000; ++i) {
    const double s = 0.25 * i;
    (void)path->append({s, 3.0 * std::sin(s / 15.0)});
  }
  auto c = std::make_unique<ConvoyController<N>>(p);
  const BicycleModel plant(p.vehicle, p.dt);
  State lead(40, 0, 0, 5), ego(33, 0.5, 0, 4), follow(27, -0.3, 0, 4.5);
  ConvoyInputs in;
  in.target_speed = 5.0;
  // Cold solve at init (allowed to do whatever init does), then the loop.
  in.ego = ego;
  in.lead = NeighbourState{lead, 0.0, kNaN};
  in.follow = NeighbourState{follow, 0.0, kNaN};
  (void)c->solve(*path, in);

  AllocCounter counter;
  counter.start();
  int solved = 0;
  for (int step = 0; step < 200; ++step) {
    in.ego = ego;
    in.lead = NeighbourState{lead, 0.02, kNaN};
    in.follow = NeighbourState{follow, -0.01, kNaN};
    const ControllerOutput out = c->solve(*path, in);
    solved += out.u_from_solver;
    ego = plant.step(ego, out.u);
    lead = plant.step(lead, Control(0.0, 0.02));
    follow = plant.step(follow, Control(0.2, -0.01));
  }
  EXPECT_EQ(counter.stop(), 0) << "allocations in the warm-started loop, N=" << N;
  EXPECT_EQ(solved, 200);
}

}  // namespace

TEST(RealtimeAlloc, CounterCatchesDeliberateAllocations) {
  if (!AllocCounter::available()) GTEST_SKIP() << "sanitizer build replaces malloc";
  AllocCounter counter;
  counter.start();
  auto p = std::make_unique<int>(5);
  escape(p.get());
  EXPECT_EQ(counter.stop(), 1);
  counter.start();
  void* m = std::malloc(64);
  escape(m);
  EXPECT_EQ(counter.stop(), 1);
  std::free(m);
  counter.start();
  std::vector<double> v(100);  // through std::allocator
  Eigen::MatrixXd dyn(10, 10);  // Eigen's aligned malloc
  escape(v.data());
  escape(dyn.data());
  EXPECT_GE(counter.stop(), 2);
  counter.start();
  EXPECT_EQ(counter.stop(), 0);
  (void)v;
  (void)dyn;
}

TEST(RealtimeAlloc, WarmStartedSolveAllocatesNothing) {
  if (!AllocCounter::available()) GTEST_SKIP() << "sanitizer build replaces malloc";
  ControllerParams p = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  // Up to ten iterations, so line search and regularisation run inside the guard too.
  p.solver.max_iterations = 10;
  solve_many_without_allocating<20>(p);
  solve_many_without_allocating<40>(p);
  solve_many_without_allocating<80>(p);
}
