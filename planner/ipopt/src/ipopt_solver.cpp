#include "calmride/planner/ipopt_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <string>

namespace calmride::planner {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Forwards Ipopt's callbacks to an Nlp; a new point is handed over only when Ipopt says new_x.
class TnlpAdapter final : public Ipopt::TNLP {
 public:
  TnlpAdapter(Nlp& nlp, const Eigen::VectorXd& x0) : nlp_(nlp), x0_(x0) {
    nlp_.bounds(x_lo_, x_hi_, g_lo_, g_hi_);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nlp_.num_variables();
    m = nlp_.num_constraints();
    nnz_jac = static_cast<Index>(nlp_.jacobian_structure().size());
    nnz_h = static_cast<Index>(nlp_.hessian_structure().size());
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) x_l[i] = x_lo_(i), x_u[i] = x_hi_(i);
    for (Index i = 0; i < m; ++i) g_l[i] = g_lo_(i), g_u[i] = g_hi_(i);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (init_z || init_lambda) return false;  // primal warm start only
    if (init_x)
      for (Index i = 0; i < n; ++i) x[i] = x0_(i);
    return true;
  }

  bool eval_f(Index, const Number* x, bool new_x, Number& f) override {
    if (new_x) nlp_.set_point(x);
    f = nlp_.objective();
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* x, bool new_x, Number* grad) override {
    if (new_x) nlp_.set_point(x);
    nlp_.gradient(grad);
    return true;
  }
  bool eval_g(Index, const Number* x, bool new_x, Index, Number* g) override {
    if (new_x) nlp_.set_point(x);
    nlp_.constraints(g);
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* rows, Index* cols, Number* values) override {
    if (!values) {
      Index e = 0;
      for (const MatrixEntry& entry : nlp_.jacobian_structure()) rows[e] = entry.row, cols[e] = entry.col, ++e;
      return true;
    }
    if (new_x) nlp_.set_point(x);
    nlp_.jacobian(values);
    return true;
  }
  bool eval_h(Index, const Number* x, bool new_x, Number sigma, Index, const Number* lambda, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    if (!values) {
      Index e = 0;
      for (const MatrixEntry& entry : nlp_.hessian_structure()) rows[e] = entry.row, cols[e] = entry.col, ++e;
      return true;
    }
    if (new_x) nlp_.set_point(x);
    nlp_.hessian(sigma, lambda, values);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index m,
                         const Number*, const Number* lambda, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_final_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    multipliers_ = m > 0 ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(lambda, m)) : Eigen::VectorXd();
    objective_ = obj_value;
  }

  Eigen::VectorXd x_final_, multipliers_;
  double objective_ = 0.0;

 private:
  Nlp& nlp_;
  Eigen::VectorXd x0_, x_lo_, x_hi_, g_lo_, g_hi_;
};

std::string status_name(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status";
}

}  // namespace

SolveResult IpoptSolver::solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options) const {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("sb", "yes");  // no banner
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("max_cpu_time", options.max_cpu_time);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  if (options.derivative_test) {
    app->Options()->SetStringValue("derivative_test", "second-order");
    app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
    app->Options()->SetNumericValue("derivative_test_tol", 1e-4);
  }
  if (!options.output_file.empty()) {
    app->Options()->SetStringValue("output_file", options.output_file);
    app->Options()->SetIntegerValue("file_print_level", 5);
  }

  SolveResult result;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    result.status = "Invalid_Option";
    result.message = "Ipopt could not be initialised with the given options";
    return result;
  }
  Ipopt::SmartPtr<TnlpAdapter> adapter = new TnlpAdapter(nlp, x0);
  const auto start = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(adapter)));
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.status = status_name(status);
  result.success = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats))
    result.iterations = stats->IterationCount();
  result.x = adapter->x_final_.size() ? adapter->x_final_ : x0;
  result.multipliers = adapter->multipliers_;
  result.objective = adapter->objective_;
  result.message = result.success ? "converged" : "Ipopt stopped with status " + result.status;
  return result;
}

}  // namespace calmride::planner
