#include "calmride/planner/ipopt_solver.hpp"

#include "tnlp_adapter.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <chrono>
#include <sstream>
#include <string>

namespace calmride::planner {
namespace {

std::string status_name(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "Unknown_Status";
}

SolveStatus solve_status(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return SolveStatus::converged;
    case Ipopt::Solved_To_Acceptable_Level:
      return SolveStatus::acceptable;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolveStatus::iteration_limit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolveStatus::time_limit;
    case Ipopt::Infeasible_Problem_Detected:
      return SolveStatus::infeasible;
    default:
      return SolveStatus::failed;
  }
}

// Barrier settings. Cold starts use Ipopt's defaults; warm starts (a shifted
// previous solution) converge in fewer iterations with a monotone barrier
// started small and the point kept near its bounds.
struct BarrierSettings {
  const char* mu_strategy;
  double mu_init, bound_push;  // bound_push is also used as bound_frac
};
constexpr BarrierSettings kColdStart{"adaptive", 0.1, 0.01};
constexpr BarrierSettings kWarmStart{"monotone", 1e-4, 1e-6};
constexpr BarrierSettings kWarmDualStart{"monotone", 1e-6, 1e-6};  // multipliers given too

}  // namespace

SolveResult IpoptSolver::do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                                  const Duals* duals) const {
  const bool dual_start = options.warm_start && duals && duals->constraints.size() == nlp.num_constraints() &&
                          duals->lower.size() == nlp.num_variables() && duals->upper.size() == nlp.num_variables();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("sb", "yes");  // no banner
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("max_cpu_time", options.max_cpu_time);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  // MUMPS: a small work-array reserve (20 %, default 1000 %; 0 % makes MUMPS fail once
  // the limit rows' inequalities delay pivots), no re-factorisation for a residual
  // check, no forced refinement: each measured faster on these small banded systems, same solutions.
  app->Options()->SetIntegerValue("mumps_mem_percent", 20);
  app->Options()->SetStringValue("fast_step_computation", "yes");
  app->Options()->SetIntegerValue("min_refinement_steps", 0);
  const BarrierSettings& barrier = dual_start ? kWarmDualStart : options.warm_start ? kWarmStart : kColdStart;
  if (dual_start) {
    app->Options()->SetStringValue("warm_start_init_point", "yes");
    app->Options()->SetNumericValue("warm_start_bound_push", barrier.bound_push);
    app->Options()->SetNumericValue("warm_start_bound_frac", barrier.bound_push);
    app->Options()->SetNumericValue("warm_start_mult_bound_push", barrier.bound_push);
  }
  app->Options()->SetStringValue("mu_strategy", barrier.mu_strategy);
  app->Options()->SetNumericValue("mu_init", barrier.mu_init);
  app->Options()->SetNumericValue("bound_push", barrier.bound_push);
  app->Options()->SetNumericValue("bound_frac", barrier.bound_push);
  if (options.derivative_test) {
    app->Options()->SetStringValue("derivative_test", "second-order");
    // Ipopt differences forward: its error is h f'' / 2, and the jerk term's
    // curvature (~5e3 in a waypoint offset) needs h = 1e-8 to stay under the tolerance.
    app->Options()->SetNumericValue("derivative_test_perturbation", 1e-8);
    app->Options()->SetNumericValue("derivative_test_tol", 1e-4);
  }
  if (!options.output_file.empty()) {
    app->Options()->SetStringValue("output_file", options.output_file);
    app->Options()->SetIntegerValue("file_print_level", 5);
  }

  SolveResult result;
  result.details.solver = "ipopt";
  std::istringstream no_options_file;  // never read an ipopt.opt from the working directory
  if (app->Initialize(no_options_file) != Ipopt::Solve_Succeeded) {
    result.details.status = "Invalid_Option";
    result.message = "Ipopt could not be initialised with the given options";
    return result;
  }
  Ipopt::SmartPtr<internal::TnlpAdapter> adapter = new internal::TnlpAdapter(nlp, x0, dual_start ? duals : nullptr);
  const auto start = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(adapter)));
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.status = solve_status(status);
  result.details.status = status_name(status);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats))
    result.iterations = stats->IterationCount();
  result.x = adapter->final_point().size() ? adapter->final_point() : x0;
  result.multipliers = adapter->final_multipliers();
  result.bound_lower = adapter->final_bound_lower();
  result.bound_upper = adapter->final_bound_upper();
  result.objective = adapter->final_objective();
  result.message = result.converged() ? "converged" : "Ipopt stopped with status " + result.details.status;
  return result;
}

}  // namespace calmride::planner
