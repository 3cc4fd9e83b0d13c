// One truck, three hosts: the lock-step simulator and convoyd's control task call the
// same stack::Truck. A recorded input sequence (what the simulator handed one truck in a
// closed-loop run) goes once through the simulator's host (sim::truck_inputs) and once
// through convoyd's control task, filled into its channels as hal_io and the DDS receive
// thread would; the commands must be identical, bit for bit, period for period.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>

#include "convoy/config/truck_config.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/sim/simulator.hpp"
#include "convoy/stack/truck_config.hpp"
#include "convoyd/control_task.hpp"

namespace {

using namespace convoy;

constexpr std::int64_t kT0 = 1'000'000'000'000;  // convoyd's mission epoch, CLOCK_MONOTONIC [ns]

struct Recording {
  sim::Scenario scenario;
  config::TruckConfig cfg;
  std::unique_ptr<control::Path> mission;
  sim::RunResult run;
};

// Runs the simulator and keeps truck `index`'s inputs and commands.
Recording record(int index, const char* scenario_file) {
  Recording r;
  r.scenario = sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/" + scenario_file);
  r.scenario.duration_s = 20.0;  // the tunnel holds its first truck for 8 s
  r.cfg = config::load_truck_config(std::string(CONVOY_CONFIG_DIR) + "/truck.yaml");
  r.cfg.runtime.truck_index = index;
  r.cfg.runtime.convoy_size = r.scenario.trucks;
  sim::SimParams sp;
  sp.controller = r.cfg.controller;
  sp.truck = stack::truck_params(r.cfg.runtime);
  sim::RunOptions o;
  o.record_inputs_of = index;
  r.run = sim::run(r.scenario, sp, o);
  r.mission = std::make_unique<control::Path>();
  control::build_path(r.scenario.path, *r.mission);
  return r;
}

std::unique_ptr<stack::Truck> make_truck(const Recording& r) {
  stack::StackParams sp;
  sp.controller = r.cfg.controller;
  const bool knows_path = r.cfg.runtime.truck_index == 1 || r.scenario.path_known_to_followers;
  return std::make_unique<stack::Truck>(stack::truck_params(r.cfg.runtime), r.cfg.controller,
                                        stack::make_convoy_stack(sp, knows_path ? r.mission.get() : nullptr));
}

// What hal_io and the receive thread would have put in the channels for this period.
void fill_channels(convoyd::Channels& ch, const sim::HostSample& s) {
  convoyd::EgoSample ego;
  ego.odom = {s.odom.t, s.odom.px, s.odom.py, s.odom.yaw, s.odom.v};
  ego.speed_measured = s.motor.speed;
  ego.steer_measured = s.motor.steer;
  ch.ego.store(ego);
  if (s.lead) ch.lead.store(*s.lead);
  if (s.follow) ch.follow.store(*s.follow);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_identical_commands(int index, const char* scenario_file) {
  const Recording rec = record(index, scenario_file);
  ASSERT_GT(rec.run.inputs.size(), 500u);
  ASSERT_EQ(rec.run.inputs.size(), rec.run.commands.size());

  // Host 1, the simulator's: a fresh truck fed through sim::truck_inputs.
  const auto sim_truck = make_truck(rec);
  // Host 2, convoyd's control task, with its channels.
  convoyd::Setup su;
  su.cfg = rec.cfg;
  su.scenario = rec.scenario;
  su.control_period_ns = std::llround(rec.cfg.controller.dt * 1e9);
  su.truck = make_truck(rec);
  auto process = std::make_unique<convoyd::Process>(su);  // megabytes of rings: not on the stack
  convoyd::Process& p = *process;
  p.t0_ns = kT0;
  p.life.store(convoyd::Lifecycle::kRunning);
  convoyd::ControlTask control(p);

  int moving = 0;
  for (std::size_t k = 0; k < rec.run.inputs.size(); ++k) {
    const sim::HostSample& s = rec.run.inputs[k];
    const hal::ActuatorCommand a = sim_truck->step(sim::truck_inputs(s)).cmd;
    fill_channels(p.ch, s);
    control.activate(kT0 + s.t_ns);
    convoyd::CommandSample b;
    ASSERT_TRUE(p.ch.command.load(b));
    ASSERT_TRUE(same_bits(a.speed, b.cmd.speed) && same_bits(a.steer, b.cmd.steer))
        << "period " << k << " (t = " << sim::seconds(s.t_ns) << " s): simulator host " << a.speed << ", " << a.steer
        << "; convoyd control task " << b.cmd.speed << ", " << b.cmd.steer;
    // ...and both are what the truck commanded inside the closed-loop run.
    ASSERT_TRUE(same_bits(a.speed, rec.run.commands[k].speed) && same_bits(a.steer, rec.run.commands[k].steer))
        << "period " << k;
    moving += a.speed > 1.0;
  }
  EXPECT_GT(moving, 300) << "the recording must exercise a moving convoy, not a standing one";
  EXPECT_EQ(sim_truck->mode(), stack::RunMode::kConvoy);
  EXPECT_EQ(su.truck->mode(), stack::RunMode::kConvoy);
}

TEST(Hosts, LeaderCommandsAreIdenticalInTheSimulatorAndInConvoyd) { expect_identical_commands(1, "infinity.yaml"); }

TEST(Hosts, MiddleTruckCommandsAreIdenticalInTheSimulatorAndInConvoyd) {
  expect_identical_commands(2, "infinity.yaml");
}

TEST(Hosts, LastTruckCommandsAreIdenticalInTheSimulatorAndInConvoyd) { expect_identical_commands(3, "tunnel.yaml"); }

// The comparison can fail: the same recording with one neighbour sample withheld from
// convoyd's side (a lost DDS sample) gives different commands.
TEST(Hosts, TheComparisonSeesADifferenceInInputs) {
  const Recording rec = record(2, "infinity.yaml");
  const auto sim_truck = make_truck(rec);
  convoyd::Setup su;
  su.cfg = rec.cfg;
  su.scenario = rec.scenario;
  su.truck = make_truck(rec);
  auto process = std::make_unique<convoyd::Process>(su);  // megabytes of rings: not on the stack
  convoyd::Process& p = *process;
  p.t0_ns = kT0;
  p.life.store(convoyd::Lifecycle::kRunning);
  convoyd::ControlTask control(p);
  bool differed = false;
  for (std::size_t k = 0; k < rec.run.inputs.size() && !differed; ++k) {
    sim::HostSample s = rec.run.inputs[k];
    const hal::ActuatorCommand a = sim_truck->step(sim::truck_inputs(s)).cmd;
    if (k >= 200 && k < 260) s.lead.reset();  // convoyd hears nothing new from its lead
    if (!s.lead) {
      convoyd::EgoSample ego;
      ego.odom = {s.odom.t, s.odom.px, s.odom.py, s.odom.yaw, s.odom.v};
      ego.speed_measured = s.motor.speed;
      ego.steer_measured = s.motor.steer;
      p.ch.ego.store(ego);
      if (s.follow) p.ch.follow.store(*s.follow);
    } else {
      fill_channels(p.ch, s);
    }
    control.activate(kT0 + s.t_ns);
    convoyd::CommandSample b;
    ASSERT_TRUE(p.ch.command.load(b));
    differed = !same_bits(a.speed, b.cmd.speed) || !same_bits(a.steer, b.cmd.steer);
  }
  EXPECT_TRUE(differed);
}

}  // namespace
