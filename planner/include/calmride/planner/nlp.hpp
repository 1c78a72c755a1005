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
  // Optional: the stage (e.g. station) of each variable, for solvers that order
  // the KKT system stage by stage; empty if the problem has no such structure.
  virtual std::vector<int> variable_stages() const { return {}; }
  // Optional: per constraint row, the variable it defines (a dynamics row
  // x_i - f(other variables) = 0, coefficient 1 on x_i), or -1; empty if none.
  virtual std::vector<int> defined_variables() const { return {}; }
};

struct SolverOptions {
  int max_iterations = 3000;
  double tolerance = 1e-8;      // relative KKT tolerance
  double max_cpu_time = 120.0;  // s per solve
  int print_level = 0;          // solver console output, 0 = silent
  // x0 is close to the solution (e.g. a receding-horizon step): an interior-point
  // solver may then start with a small barrier and keep the point near its bounds.
  bool warm_start = false;
  bool derivative_test = false;  // run the solver's own first and second order derivative checker
  std::string output_file;       // if set, the solver's log goes there (most detailed level)
};

enum class SolveStatus {
  converged,   // to the requested tolerance
  acceptable,  // to the solver's looser "acceptable" tolerance only
  iteration_limit,
  time_limit,
  infeasible,  // the solver found the constraints locally infeasible
  failed,      // any other stop: numerical trouble, invalid problem or options
};
const char* to_string(SolveStatus status);

// What only one solver can say.
struct SolverDetails {
  std::string solver;  // e.g. "ipopt"
  std::string status;  // the solver's own status name, e.g. "Solve_Succeeded"
};

// Multipliers to start from (a warm start), in the sign convention of SolveResult.
struct Duals {
  Eigen::VectorXd constraints;   // lambda, size num_constraints()
  Eigen::VectorXd lower, upper;  // bound multipliers z_L, z_U >= 0, size num_variables()
};

struct SolveResult {
  SolveStatus status = SolveStatus::failed;
  bool converged() const { return status == SolveStatus::converged; }
  // Converged, or close enough to be used (the solver's acceptable level).
  bool usable() const { return status == SolveStatus::converged || status == SolveStatus::acceptable; }
  SolverDetails details;
  std::string message;  // human-readable explanation
  int iterations = 0;
  double solve_time_s = 0.0;  // wall-clock
  double objective = 0.0;
  Eigen::VectorXd x;  // final primal point
  // Lagrangian f + lambda^T g - z_L^T (x - x_lo) + z_U^T (x - x_hi) (Ipopt's convention).
  Eigen::VectorXd multipliers;               // constraint multipliers lambda
  Eigen::VectorXd bound_lower, bound_upper;  // z_L, z_U (empty if the solver gives none)
  Duals duals() const { return {multipliers, bound_lower, bound_upper}; }
};

class NlpSolver {
 public:
  virtual ~NlpSolver() = default;
  // `x0` of size num_variables(); `duals`, if given, start the multipliers (a warm
  // start). Results do not depend on earlier calls.
  SolveResult solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                    const Duals* duals = nullptr) const {
    return do_solve(nlp, x0, options, duals);
  }

 protected:
  virtual SolveResult do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                               const Duals* duals) const = 0;
};

}  // namespace calmride::planner
