#pragma once
// A sparse nonlinear program, solver-neutral:  min f(x)  s.t.  g_lo <= g(x) <= g_hi,
// x_lo <= x <= x_hi. Sparsity patterns are fixed at construction and never change.
// The solver adapter (planner/ipopt) is the only code that knows a solver.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace calmride::planner {

struct MatrixEntry {
  int row = 0, col = 0;
};

class Nlp {
 public:
  virtual ~Nlp() = default;
  virtual int num_variables() const = 0;
  virtual int num_constraints() const = 0;
  virtual void bounds(Eigen::VectorXd& x_lo, Eigen::VectorXd& x_hi, Eigen::VectorXd& g_lo,
                      Eigen::VectorXd& g_hi) const = 0;
  virtual Eigen::VectorXd initial_guess() const = 0;
  virtual const std::vector<MatrixEntry>& jacobian_structure() const = 0;
  // Lower triangle (row >= col) of the Hessian of the Lagrangian.
  virtual const std::vector<MatrixEntry>& hessian_structure() const = 0;

  // Evaluation at the point last given to set_point (values are cached per point).
  virtual void set_point(const double* x) = 0;
  virtual double objective() = 0;
  virtual void gradient(double* grad) = 0;
  virtual void constraints(double* g) = 0;
  virtual void jacobian(double* values) = 0;
  // sigma * Hess f + sum_i lambda_i Hess g_i, in hessian_structure() order.
  virtual void hessian(double sigma, const double* lambda, double* values) = 0;
};

struct SolverOptions {
  int max_iterations = 3000;
  double tolerance = 1e-8;      // relative KKT tolerance
  double max_cpu_time = 120.0;  // s per solve
  int print_level = 0;          // solver console output, 0 = silent
  // Barrier settings. Warm-started solves (receding horizon) converge in fewer
  // iterations with a monotone barrier started small and points kept near bounds.
  bool monotone_barrier = false;  // Ipopt mu_strategy monotone (default adaptive)
  double barrier_init = 0.1;      // Ipopt mu_init
  double bound_push = 0.01;       // Ipopt bound_push and bound_frac
  bool derivative_test = false; // run the solver's own first and second order derivative checker
  std::string output_file;      // if set, the solver's log goes there (print level 5)
};

struct SolveResult {
  bool success = false;       // converged to the requested tolerance
  std::string status;         // solver's status name, e.g. "Solve_Succeeded"
  std::string message;        // human-readable explanation
  int iterations = 0;
  double solve_time_s = 0.0;  // wall-clock
  double objective = 0.0;
  Eigen::VectorXd x;          // final primal point
  Eigen::VectorXd multipliers;  // constraint multipliers
};

class NlpSolver {
 public:
  virtual ~NlpSolver() = default;
  // `x0` of size num_variables(); the solver is stateless between calls.
  virtual SolveResult solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options) const = 0;
};

}  // namespace calmride::planner
