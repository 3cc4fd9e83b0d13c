#pragma once
// The truck policy's parameters from the truck file (config/truck.yaml, runtime.*): the
// one conversion, used by convoyd and convoy-sim alike.
#include <memory>

#include "convoy/config/truck_config.hpp"
#include "convoy/stack/any_stack.hpp"
#include "convoy/stack/truck.hpp"

namespace convoy::stack {

[[nodiscard]] inline TruckParams truck_params(const config::RuntimeParams& rp) {
  TruckParams p;
  p.index = rp.truck_index;
  p.convoy_size = rp.convoy_size;
  p.ego_timeout_s = rp.ego_timeout_s;
  p.neighbour_timeout_s = rp.neighbour_timeout_s;
  p.init_timeout_s = rp.init_timeout_s;
  p.fallbacks_to_stop = rp.fallbacks_to_stop;
  p.stop_decel = rp.stop_decel;
  p.degrade_s = rp.degrade_s;
  p.degrade_speed_factor = rp.degrade_speed_factor;
  p.degrade_time_gap_s = rp.degrade_time_gap_s;
  return p;
}

// The truck as convoyd runs it (and convoy-log replay rebuilds it): our controller, on
// the mission's path where the truck knows it (the first truck always, the others when
// the scenario shares the path).
[[nodiscard]] inline std::unique_ptr<Truck> make_truck(const config::TruckConfig& cfg, bool path_known_to_followers,
                                                       const control::Path* mission) {
  StackParams sp;
  sp.controller = cfg.controller;
  const bool knows_path = cfg.runtime.truck_index == 1 || path_known_to_followers;
  return std::make_unique<Truck>(truck_params(cfg.runtime), cfg.controller,
                                 make_convoy_stack(sp, knows_path ? mission : nullptr));
}

}  // namespace convoy::stack
