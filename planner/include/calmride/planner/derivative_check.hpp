#pragma once
// A derivative checker for any Nlp (like Ceres' GradientChecker): the gradient,
// the constraint Jacobian and the Hessian of the Lagrangian against central
// finite differences, with the largest error and where it is. Structural
// zeros are checked too (an entry missing from a pattern shows as an error).
#include "calmride/planner/nlp.hpp"

#include <Eigen/Core>

#include <string>

namespace calmride::planner {

struct DerivativeError {
  double max_error = 0.0;  // |analytic - numeric| / max(1, |analytic|, |numeric|)
  int row = -1, col = -1;  // the worst entry (row -1 for the gradient)
  double analytic = 0.0, numeric = 0.0;
};

struct DerivativeReport {
  DerivativeError gradient, jacobian, hessian;
  double max_error() const;
  std::string brief_report() const;  // one line
};

// At x, with multipliers lambda (size num_constraints) and objective factor
// sigma; central differences with step relative_step * max(1, |x_i|). The
// Hessian is differenced from the analytic Lagrangian gradient (checked first).
DerivativeReport check_derivatives(Nlp& nlp, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda,
                                   double sigma = 1.0, double relative_step = 1e-6);

}  // namespace calmride::planner
