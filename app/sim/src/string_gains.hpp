#pragma once
// String stability of a run (RunResult::string_gains and the fields beside it): the
// run's second half kept period by period, and the amplitudes at the leader's excitation
// measured from it when the run ends (a lock-in; app/sim/README.md, "String stability").
#include <cstddef>
#include <vector>

#include "convoy/sim/simulator.hpp"

namespace convoy::sim {

class StringWindow {
 public:
  StringWindow(int trucks, double dt);

  // One period: its time and the leader's commanded target speed, then each truck's speed
  // and gap error (the distance to the truck ahead minus the gap its policy wants; not
  // used for truck 0).
  void period(double t, double target);
  void truck(int i, double speed, double gap_error);

  // The excitation, the gains and their maxima into r; nothing without an excitation.
  void finish(RunResult& r) const;

 private:
  int trucks_;
  double dt_;
  std::vector<double> t_, target_;               // per period
  std::vector<std::vector<double>> speed_, gap_;  // per truck, per period
};

}  // namespace convoy::sim
