#pragma once
// Ipopt behind the solver-neutral NlpSolver interface. Ipopt's headers and
// library stay private to this target.
#include "calmride/planner/nlp.hpp"

namespace calmride::planner {

class IpoptSolver final : public NlpSolver {
 protected:
  SolveResult do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                       const Duals* duals) const override;
};

}  // namespace calmride::planner
