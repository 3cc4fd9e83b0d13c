#pragma once
// The paper's base controller as a per-truck stack with the same step() shape as
// TruckStack, so the simulator runs either behind one interface. It follows its
// predecessor's breadcrumbs (or the predefined path) and ignores its follower.
#include <memory>

#include "convoy/control/base_controller.hpp"
#include "convoy/stack/truck_stack.hpp"

namespace convoy::stack {

class BaseStack {
 public:
  BaseStack(const control::BaseParams& p, const StackParams& sp, const control::Path* path);
  StackOutputs step(const StackInputs& in, double t);
  [[nodiscard]] const control::Path& path() const { return path_.path(); }

 private:
  control::BaseController ctl_;
  StackParams sp_;
  ConvoyPath path_;
};

}  // namespace convoy::stack
