#pragma once
// calmride's own primal-dual interior-point NLP solver, written for the planning
// problem's structure: the KKT system, ordered stage by stage, is banded and is
// factorised by BandedLdlt with inertia correction; an l1-merit backtracking line
// search with one second-order correction; the Fiacco-McCormick (monotone)
// barrier update. No restoration phase: a step that cannot be found ends the
// solve with a clean `failed` status (the receding-horizon planner then falls back).
// Structure (orderings, index maps, storage) is cached per problem shape (up to
// kCachedShapes of them, e.g. every horizon length of a receding-horizon run's
// last steps), so a solver object reused across steps and runs rebuilds nothing.
#include "calmride/planner/nlp.hpp"

#include <memory>
#include <mutex>
#include <vector>

namespace calmride::planner {
namespace internal {
struct InteriorPointWorkspace;  // interior_point.cpp
}

class InteriorPointSolver final : public NlpSolver {
 public:
  InteriorPointSolver();
  ~InteriorPointSolver() override;

 protected:
  SolveResult do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                       const Duals* duals) const override;

 private:
  static constexpr std::size_t kCachedShapes = 32;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<internal::InteriorPointWorkspace>> cached_;  // most recently used first
};

}  // namespace calmride::planner
