#pragma once
// A small dense convex QP for the MPC controller:
//   min 1/2 x' H x + g' x   subject to   lower <= G x <= upper   (row by row),
// solved by a primal-dual interior point with Mehrotra's predictor-corrector.
// Rows are dense but each knows the range of its nonzeros, so the normal
// matrix H + G' W G costs what the rows' lengths cost (box rows one entry).
#include "calmride/core/method_status.hpp"

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace calmride::tracking::internal {

struct QpProblem {
  Eigen::MatrixXd hessian;  // n x n, symmetric positive definite
  Eigen::VectorXd gradient;
  Eigen::MatrixXd rows;          // m x n
  Eigen::VectorXd lower, upper;  // m; +-infinity: that side is free
  std::vector<int> first, last;  // m: the nonzeros of row i are in columns first[i] .. last[i]
  int num_variables() const { return static_cast<int>(gradient.size()); }
  int num_rows() const { return static_cast<int>(rows.rows()); }
  // Row i with nonzeros in [first, last]; the caller fills rows.row(i).
  void add_row(int first_column, int last_column, double lower_bound, double upper_bound);
  void resize(int variables);  // clears rows
};

struct QpOptions {
  int max_iterations = 40;
  double tolerance = 1e-9;  // on the scaled residuals and the complementarity
};

struct QpSolution {
  Eigen::VectorXd x;
  // Multipliers of lower and upper sides (>= 0); stationarity: H x + g - G' (lower - upper) = 0.
  Eigen::VectorXd lower_multipliers, upper_multipliers;
  int iterations = 0;
  core::MethodStatus status = core::MethodStatus::iteration_limit;
  bool converged() const { return status == core::MethodStatus::converged; }
};

// `start` (size n, may be empty) warm-starts the primal point.
QpSolution solve_qp(const QpProblem& problem, const Eigen::VectorXd& start, const QpOptions& options = {});

inline constexpr double kQpInfinity = std::numeric_limits<double>::infinity();

}  // namespace calmride::tracking::internal
