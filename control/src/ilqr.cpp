#include "convoy/control/ilqr.hpp"

namespace convoy::control {

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kIterationLimit: return "iteration_limit";
    case SolveStatus::kInvalidInput: return "invalid_input";
    case SolveStatus::kNumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

}  // namespace convoy::control
