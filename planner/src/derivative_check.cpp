#include "calmride/planner/derivative_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace calmride::planner {
namespace {

void compare(DerivativeError& e, int row, int col, double analytic, double numeric) {
  const double error = std::abs(analytic - numeric) / std::max(1.0, std::max(std::abs(analytic), std::abs(numeric)));
  if (error > e.max_error || e.col < 0) e = {std::max(error, e.max_error), row, col, analytic, numeric};
}

Eigen::MatrixXd dense(const std::vector<MatrixEntry>& structure, const std::vector<double>& values, int rows, int cols,
                      bool symmetric) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(rows, cols);
  for (std::size_t e = 0; e < structure.size(); ++e) {
    m(structure[e].row, structure[e].col) += values[e];
    if (symmetric && structure[e].row != structure[e].col) m(structure[e].col, structure[e].row) += values[e];
  }
  return m;
}

}  // namespace

double DerivativeReport::max_error() const {
  return std::max({gradient.max_error, jacobian.max_error, hessian.max_error});
}

std::string DerivativeReport::brief_report() const {
  char line[320];
  std::snprintf(line, sizeof line,
                "max relative error: gradient %.2e (x[%d]), Jacobian %.2e (%d, %d), Hessian %.2e (%d, %d)",
                gradient.max_error, gradient.col, jacobian.max_error, jacobian.row, jacobian.col, hessian.max_error,
                hessian.row, hessian.col);
  return line;
}

DerivativeReport check_derivatives(Nlp& nlp, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda, double sigma,
                                   double relative_step) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  auto step = [&](int i) { return relative_step * std::max(1.0, std::abs(x(i))); };
  auto lagrangian_gradient = [&](const Eigen::VectorXd& at) {
    Eigen::VectorXd g(n);
    nlp.set_point(at.data());
    nlp.gradient(g.data());
    g *= sigma;
    std::vector<double> jac(nlp.jacobian_structure().size());
    nlp.jacobian(jac.data());
    for (std::size_t e = 0; e < jac.size(); ++e)
      g(nlp.jacobian_structure()[e].col) += lambda(nlp.jacobian_structure()[e].row) * jac[e];
    return g;
  };

  DerivativeReport report;
  Eigen::VectorXd gradient(n);
  std::vector<double> jacobian(nlp.jacobian_structure().size()), hessian(nlp.hessian_structure().size());
  nlp.set_point(x.data());
  nlp.gradient(gradient.data());
  nlp.jacobian(jacobian.data());
  nlp.hessian(sigma, lambda.data(), hessian.data());
  const Eigen::MatrixXd jac = dense(nlp.jacobian_structure(), jacobian, m, n, false);
  const Eigen::MatrixXd hess = dense(nlp.hessian_structure(), hessian, n, n, true);

  Eigen::VectorXd gp(m), gm(m);
  for (int i = 0; i < n; ++i) {
    const double h = step(i);
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h, xm(i) -= h;
    nlp.set_point(xp.data());
    const double fp = nlp.objective();
    nlp.constraints(gp.data());
    nlp.set_point(xm.data());
    const double fm = nlp.objective();
    nlp.constraints(gm.data());
    compare(report.gradient, -1, i, gradient(i), (fp - fm) / (2 * h));
    for (int r = 0; r < m; ++r) compare(report.jacobian, r, i, jac(r, i), (gp(r) - gm(r)) / (2 * h));
    const Eigen::VectorXd fd = (lagrangian_gradient(xp) - lagrangian_gradient(xm)) / (2 * h);
    for (int r = 0; r < n; ++r) compare(report.hessian, r, i, hess(r, i), fd(r));
  }
  return report;
}

}  // namespace calmride::planner
