#pragma once
// Ipopt behind the solver-neutral NlpSolver interface. Ipopt's headers and
// library stay private to this target.
#include "calmride/planner/nlp.hpp"

namespace calmride::planner {

class IpoptSolver final : public NlpSolver {
 public:
  SolveResult solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options) const override;
};

}  // namespace calmride::planner
