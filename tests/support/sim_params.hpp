#pragma once
// The simulator's parameters as the tests run it: the shipped controller file, the base
// controller's gap and headway taken from it (as convoy-sim does), the truck policy's
// defaults.
#include <string>

#include "convoy/config/controller_config.hpp"
#include "convoy/sim/simulator.hpp"

namespace convoy::testing {

inline sim::SimParams shipped_sim_params() {
  sim::SimParams p;
  p.controller = config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  p.base.min_gap = p.controller.gains.k_min_gap;
  p.base.headway = p.controller.gains.lambda1;
  return p;
}

}  // namespace convoy::testing
