// The NLP formulation: every derivative against central finite differences,
// structure declared once, objective against an independent evaluation.
#include "calmride/planner/integral.hpp"
#include "calmride/planner/kinematics.hpp"
#include "calmride/planner/problem.hpp"

#include "internal/jet.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

using namespace calmride;
using namespace calmride::planner;

namespace {

PlanningProblem make_problem(Objective objective, const std::string& scenario = "s-bend") {
  const scenarios::Route route(scenarios::load_scenario(scenario));
  PlannerOptions options;
  options.objective = objective;
  options.weight = 1.3;
  return PlanningProblem(integral_setup(route, options));
}

// A point away from the initial guess, with non-trivial offsets and states.
Eigen::VectorXd perturbed_point(PlanningProblem& p, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd x = p.initial_guess();
  for (int k = 0; k < p.stations(); ++k) {
    x(p.y_index(k)) += 0.3 * u(rng);
    x(p.v_index(k)) *= 1.0 + 0.1 * u(rng);
  }
  p.complete_states(x);
  for (int i = 0; i < x.size(); ++i) x(i) += 0.01 * u(rng);  // off the constraint manifold too
  return x;
}

double relative_error(double a, double b) { return std::abs(a - b) / std::max(1.0, std::max(std::abs(a), std::abs(b))); }

}  // namespace

TEST(Jet, DerivativesMatchFiniteDifferences) {
  using J = internal::Jet<3>;
  auto f = [](const auto& a, const auto& b, const auto& c) {
    using std::atan2, std::exp, std::sqrt;
    return atan2(a * b - c, exp(0.3 * c) + a) / sqrt(a * a + b * b + 1.0) + (a - b) / (c + 4.0);
  };
  const double x[3] = {0.7, -0.4, 1.1};
  const J r = f(J::variable(x[0], 0), J::variable(x[1], 1), J::variable(x[2], 2));
  EXPECT_NEAR(r.v, f(x[0], x[1], x[2]), 1e-15);
  const double h = 1e-5;
  for (int i = 0; i < 3; ++i) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    xp[i] += h, xm[i] -= h;
    EXPECT_NEAR(r.g(i), (f(xp[0], xp[1], xp[2]) - f(xm[0], xm[1], xm[2])) / (2 * h), 1e-8);
    for (int j = 0; j < 3; ++j) {
      // d/dx_j of the exact gradient component i, by central differences of the jet's gradient.
      double yp[3] = {x[0], x[1], x[2]}, ym[3] = {x[0], x[1], x[2]};
      yp[j] += h, ym[j] -= h;
      const J rp = f(J::variable(yp[0], 0), J::variable(yp[1], 1), J::variable(yp[2], 2));
      const J rm = f(J::variable(ym[0], 0), J::variable(ym[1], 1), J::variable(ym[2], 2));
      EXPECT_NEAR(r.h(i, j), (rp.g(i) - rm.g(i)) / (2 * h), 1e-7);
    }
  }
}

class ProblemDerivatives : public ::testing::TestWithParam<Objective> {};

TEST_P(ProblemDerivatives, GradientMatchesFiniteDifferences) {
  PlanningProblem p = make_problem(GetParam());
  Eigen::VectorXd x = perturbed_point(p, 1);
  const int n = p.num_variables();
  Eigen::VectorXd grad(n);
  p.set_point(x.data());
  p.gradient(grad.data());
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x(i)));
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h, xm(i) -= h;
    p.set_point(xp.data());
    const double fp = p.objective();
    p.set_point(xm.data());
    const double fm = p.objective();
    worst = std::max(worst, relative_error(grad(i), (fp - fm) / (2 * h)));
  }
  EXPECT_LT(worst, 1e-6) << "max relative gradient error";
}

TEST(Problem, MaHasNoConstraints) {
  PlanningProblem p = make_problem(Objective::ma);
  EXPECT_EQ(p.num_constraints(), 0);
  EXPECT_TRUE(p.jacobian_structure().empty());
  EXPECT_EQ(p.num_variables(), 2 * p.stations());
}

TEST(Problem, JacobianMatchesFiniteDifferences) {
  PlanningProblem p = make_problem(Objective::ms);
  const int n = p.num_variables(), m = p.num_constraints();
  Eigen::VectorXd x = perturbed_point(p, 2);
  const auto& structure = p.jacobian_structure();
  std::vector<double> values(structure.size());
  p.set_point(x.data());
  p.jacobian(values.data());
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(m, n);
  for (std::size_t e = 0; e < structure.size(); ++e) analytic(structure[e].row, structure[e].col) += values[e];
  double worst = 0.0;
  Eigen::VectorXd gp(m), gm(m);
  for (int i = 0; i < n; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x(i)));
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h, xm(i) -= h;
    p.set_point(xp.data());
    p.constraints(gp.data());
    p.set_point(xm.data());
    p.constraints(gm.data());
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    for (int r = 0; r < m; ++r) worst = std::max(worst, relative_error(analytic(r, i), fd(r)));
  }
  EXPECT_LT(worst, 1e-6) << "max relative Jacobian error (structural zeros included)";
}

TEST_P(ProblemDerivatives, HessianOfLagrangianMatchesFiniteDifferences) {
  PlanningProblem p = make_problem(GetParam());
  const int n = p.num_variables(), m = p.num_constraints();
  Eigen::VectorXd x = perturbed_point(p, 3);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::VectorXd lambda(m);
  for (int r = 0; r < m; ++r) lambda(r) = u(rng);
  const double sigma = 0.7;
  // Gradient of the Lagrangian from the (already checked) gradient and Jacobian.
  auto lagrangian_gradient = [&](const Eigen::VectorXd& at) {
    Eigen::VectorXd g(n);
    p.set_point(at.data());
    p.gradient(g.data());
    g *= sigma;
    std::vector<double> jac(p.jacobian_structure().size());
    p.jacobian(jac.data());
    for (std::size_t e = 0; e < jac.size(); ++e)
      g(p.jacobian_structure()[e].col) += lambda(p.jacobian_structure()[e].row) * jac[e];
    return g;
  };
  std::vector<double> values(p.hessian_structure().size());
  p.set_point(x.data());
  p.hessian(sigma, lambda.data(), values.data());
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t e = 0; e < values.size(); ++e) {
    const MatrixEntry& entry = p.hessian_structure()[e];
    analytic(entry.row, entry.col) += values[e];
    if (entry.row != entry.col) analytic(entry.col, entry.row) += values[e];
  }
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x(i)));
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h, xm(i) -= h;
    const Eigen::VectorXd fd = (lagrangian_gradient(xp) - lagrangian_gradient(xm)) / (2 * h);
    for (int r = 0; r < n; ++r) worst = std::max(worst, relative_error(analytic(r, i), fd(r)));
  }
  EXPECT_LT(worst, 1e-5) << "max relative Hessian error (structural zeros included)";
}

TEST_P(ProblemDerivatives, SparsityIsDeclaredOnceLowerTriangularAndUnique) {
  PlanningProblem p = make_problem(GetParam());
  const auto jac = p.jacobian_structure();
  const auto hess = p.hessian_structure();
  std::set<std::pair<int, int>> seen;
  for (const MatrixEntry& e : hess) {
    EXPECT_GE(e.row, e.col);
    EXPECT_TRUE(seen.insert({e.row, e.col}).second) << "duplicate Hessian entry";
  }
  seen.clear();
  for (const MatrixEntry& e : jac) EXPECT_TRUE(seen.insert({e.row, e.col}).second) << "duplicate Jacobian entry";
  // Evaluating at different points never changes the pattern.
  for (unsigned seed : {5u, 6u}) {
    Eigen::VectorXd x = perturbed_point(p, seed);
    std::vector<double> h(hess.size()), j(jac.size());
    std::vector<double> lambda(static_cast<std::size_t>(p.num_constraints()), 1.0);
    p.set_point(x.data());
    p.hessian(1.0, lambda.data(), h.data());
    p.jacobian(j.data());
  }
  ASSERT_EQ(p.hessian_structure().size(), hess.size());
  for (std::size_t e = 0; e < hess.size(); ++e) EXPECT_EQ(p.hessian_structure()[e].row, hess[e].row);
  // Banded: a Hessian entry couples variables at most two stations apart.
  const int stride = p.num_variables() / p.stations();
  for (const MatrixEntry& e : hess) EXPECT_LE(e.row / stride - e.col / stride, 2);
}

INSTANTIATE_TEST_SUITE_P(Objectives, ProblemDerivatives, ::testing::Values(Objective::ms, Objective::ma),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

TEST(Problem, ObjectiveEqualsIndependentComfortEvaluation) {
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlanningProblem p = make_problem(objective);
    Eigen::VectorXd x = perturbed_point(p, 8);
    p.complete_states(x);  // on the dynamics manifold
    p.set_point(x.data());
    const double f = p.objective();
    const Kinematics kin = compute_kinematics(p.waypoints(x), p.speeds(x), p.setup().previous_point);
    const ComfortMetrics m = evaluate_comfort(kin.series(), p.setup().comfort);
    const double d = objective == Objective::ms ? m.d_ms : m.d_ma;
    EXPECT_NEAR(f, d + p.setup().weight * kin.travel_time, 1e-9 * f) << to_string(objective);
    if (objective == Objective::ms) {
      std::vector<double> g(static_cast<std::size_t>(p.num_constraints()));
      p.constraints(g.data());
      for (double v : g) EXPECT_NEAR(v, 0.0, 1e-12);
    }
  }
}

TEST(Problem, FixedValuesHaveEqualBounds) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  PlanningProblem p = make_problem(Objective::ms);
  Eigen::VectorXd xl, xu, gl, gu;
  p.bounds(xl, xu, gl, gu);
  EXPECT_EQ(xl(p.v_index(0)), xu(p.v_index(0)));
  EXPECT_NEAR(xl(p.v_index(0)), route.scenario().initial_speed, 1e-12);
  EXPECT_EQ(xl(p.v_index(p.stations() - 1)), xu(p.v_index(p.stations() - 1)));
  EXPECT_EQ(xl(p.y_index(0)), 0.0);
  EXPECT_EQ(xu(p.y_index(0)), 0.0);
  for (int axis = 0; axis < 2; ++axis) EXPECT_EQ(xl(p.state_index(0, axis, 0)), xu(p.state_index(0, axis, 0)));
  EXPECT_EQ(gl.size(), p.num_constraints());
  EXPECT_TRUE((gl.array() == 0.0).all() && (gu.array() == 0.0).all());
}
