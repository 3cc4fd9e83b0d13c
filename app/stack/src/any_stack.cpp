#include "convoy/stack/any_stack.hpp"

#include <algorithm>

#include "convoy/stack/base_stack.hpp"

namespace convoy::stack {
namespace {

template <int N>
class Convoy final : public AnyStack {
 public:
  Convoy(const StackParams& p, const control::Path* path) : s_(p, path), lead_(p.speed_lead_s) {}
  StackOutputs step(const StackInputs& in, double t) override { return s_.step(in, t); }
  int plan(std::span<control::State> out) const override {
    const auto& X = s_.plan();
    const int n = std::min<int>(static_cast<int>(out.size()), static_cast<int>(X.size()));
    for (int k = 0; k < n; ++k) out[static_cast<std::size_t>(k)] = X[static_cast<std::size_t>(k)];
    return n;
  }
  bool replace_path(const control::Path& p) override {
    s_.replace_path(p);
    return true;
  }
  bool inject_solver_divergence(int solves) override {
    s_.inject_solver_divergence(solves);
    return true;
  }
  double speed_lead_s() const override { return lead_; }

 private:
  TruckStack<N> s_;
  double lead_;
};

class Base final : public AnyStack {
 public:
  Base(const control::BaseParams& b, const StackParams& p, const control::Path* path)
      : s_(b, p, path), lead_(p.speed_lead_s) {}
  StackOutputs step(const StackInputs& in, double t) override { return s_.step(in, t); }
  int plan(std::span<control::State>) const override { return 0; }
  bool replace_path(const control::Path&) override { return false; }
  bool inject_solver_divergence(int) override { return false; }
  double speed_lead_s() const override { return lead_; }

 private:
  BaseStack s_;
  double lead_;
};

}  // namespace

std::unique_ptr<AnyStack> make_convoy_stack(const StackParams& p, const control::Path* path) {
  switch (p.controller.horizon) {
    case 20: return std::make_unique<Convoy<20>>(p, path);
    case 80: return std::make_unique<Convoy<80>>(p, path);
    default: return std::make_unique<Convoy<40>>(p, path);
  }
}

std::unique_ptr<AnyStack> make_base_stack(const control::BaseParams& b, const StackParams& p,
                                          const control::Path* path) {
  return std::make_unique<Base>(b, p, path);
}

}  // namespace convoy::stack
