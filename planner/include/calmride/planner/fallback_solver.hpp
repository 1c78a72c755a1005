#pragma once
// A solver that hands a failed solve to a second one: calmride's own solver
// first, Ipopt (the reference) when it does not reach a usable point.
// The result's details.solver names who produced it ("calmride" or "calmride>ipopt").
#include "calmride/planner/nlp.hpp"

namespace calmride::planner {

class FallbackSolver final : public NlpSolver {
 public:
  FallbackSolver(const NlpSolver& primary, const NlpSolver& secondary) : primary_(primary), secondary_(secondary) {}

 protected:
  SolveResult do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                       const Duals* duals) const override {
    SolveResult first = primary_.solve(nlp, x0, options, duals);
    if (first.usable()) return first;
    SolveResult second = secondary_.solve(nlp, x0, options, duals);
    second.details.solver = first.details.solver + ">" + second.details.solver;
    second.message += " (after " + first.details.solver + ": " + first.details.status + ")";
    second.iterations += first.iterations;
    second.solve_time_s += first.solve_time_s;
    return second;
  }

 private:
  const NlpSolver& primary_;
  const NlpSolver& secondary_;
};

}  // namespace calmride::planner
