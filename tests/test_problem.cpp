// The NLP formulation: every derivative against central finite differences,
// structure declared once, objective against an independent evaluation.
#include "calmride/planner/derivative_check.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/kinematics.hpp"
#include "calmride/planner/problem.hpp"

#include "calmride/core/input_error.hpp"
#include "internal/jet.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

using namespace calmride;
using namespace calmride::planner;

namespace {

// limits: every drivability limit and the jerk term on (off: the plain problem, no jerk term).
PlanningProblem make_problem(Objective objective, const std::string& scenario = "s-bend", EndConditions end = {},
                             bool limits = false, KinematicsModel kinematics = KinematicsModel::paper) {
  const scenarios::Route route(scenarios::load_scenario(scenario));
  PlannerOptions options;
  options.objective = objective;
  options.kinematics = kinematics;
  options.weight = 1.3;
  options.end = end;
  if (limits) options.constraints = {2.0, 1.5, 1.8};
  options.jerk_weight = limits ? 0.7 : 0.0;
  return PlanningProblem(integral_setup(route, options));
}

EndConditions free_offset_aligned() {
  EndConditions end;
  end.fix_offset = false;
  return end;
}

// A point away from the initial guess, with non-trivial offsets (+-offset_scale m),
// speeds (+-speed_scale relative) and states.
Eigen::VectorXd perturbed_point(PlanningProblem& p, unsigned seed, double offset_scale = 0.3,
                                double speed_scale = 0.1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd x = p.initial_guess();
  for (int k = 0; k < p.stations(); ++k) {
    x(p.y_index(k)) += offset_scale * u(rng);
    x(p.v_index(k)) *= 1.0 + speed_scale * u(rng);
  }
  p.complete_states(x);
  for (int i = 0; i < x.size(); ++i) x(i) += 0.01 * u(rng);  // off the constraint manifold too
  return x;
}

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

// Gradient, Jacobian and the Hessian of the Lagrangian (random multipliers from
// `seed`, sigma 0.7) at x against central differences.
void expect_derivatives_match(PlanningProblem& p, const Eigen::VectorXd& x, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::VectorXd lambda(p.num_constraints());
  for (int r = 0; r < lambda.size(); ++r) lambda(r) = u(rng);
  const DerivativeReport report = check_derivatives(p, x, lambda, 0.7);
  EXPECT_LT(report.gradient.max_error, 1e-6) << report.brief_report();
  EXPECT_LT(report.jacobian.max_error, 1e-6) << report.brief_report();
  EXPECT_LT(report.hessian.max_error, 1e-5) << report.brief_report();
}

// Gradient, Jacobian and Hessian of the Lagrangian against finite differences
// (structural zeros included), at a point off the constraint manifold.
TEST_P(ProblemDerivatives, AllDerivativesMatchFiniteDifferences) {
  // A free final offset with an aligned heading adds the end row y_{N-2} = y_{N-1}.
  PlanningProblem p = make_problem(GetParam(), "s-bend", free_offset_aligned());
  expect_derivatives_match(p, perturbed_point(p, 3), 4);
}

// The optional limit rows and the jerk term, all on: the same finite-difference check.
TEST_P(ProblemDerivatives, LimitRowsAndJerkTermMatchFiniteDifferences) {
  PlanningProblem p = make_problem(GetParam(), "s-bend", free_offset_aligned(), true);
  EXPECT_EQ(p.limit_rows(), 3);
  // A gentle point (+-3 cm, +-0.5 % speed): at the default one the accelerations
  // jump by ~10 m/s^2 between segments, the jerk term reaches ~4e4, and the central
  // differences' rounding (~1e-10 of the objective) alone exceeds the tolerance.
  expect_derivatives_match(p, perturbed_point(p, 5, 0.03, 0.005), 6);
}

// The continuous kinematics' a_y = v_k^2 kappa_k (Menger curvature of three
// waypoints): every derivative against finite differences, alone and with the
// limit rows and the jerk term.
TEST_P(ProblemDerivatives, ContinuousKinematicsMatchFiniteDifferences) {
  PlanningProblem p = make_problem(GetParam(), "s-bend", free_offset_aligned(), false, KinematicsModel::continuous);
  expect_derivatives_match(p, perturbed_point(p, 13), 14);
  PlanningProblem limited =
      make_problem(GetParam(), "s-bend", free_offset_aligned(), true, KinematicsModel::continuous);
  expect_derivatives_match(limited, perturbed_point(limited, 15, 0.03, 0.005), 16);
}

// The limit rows evaluate the plain accelerations the plan reports, and the jerk
// term is the sum the option documents.
TEST(Problem, LimitRowsAndJerkTermEvaluateThePlansKinematics) {
  PlanningProblem with = make_problem(Objective::ma, "s-bend", {}, true);
  PlanningProblem without = make_problem(Objective::ma, "s-bend");
  const Eigen::VectorXd x = perturbed_point(with, 8);
  with.set_point(x.data());
  without.set_point(x.data());
  const Kinematics kin = compute_kinematics(with.waypoints(x), with.speeds(x), with.setup().previous_point);
  Eigen::VectorXd g(with.num_constraints());
  with.constraints(g.data());
  double jerk = 0.0;
  for (int k = 0; k + 1 < with.stations(); ++k) {
    const auto kk = static_cast<std::size_t>(k);
    EXPECT_NEAR(g(with.limit_row(k, 0)), (kin.ax[kk] * kin.ax[kk] + kin.ay[kk] * kin.ay[kk]) / 4.0,
                1e-9);  // / max_accel^2
    EXPECT_NEAR(g(with.limit_row(k, 1)), kin.ax[kk] / 1.5, 1e-12);
    EXPECT_NEAR(g(with.limit_row(k, 2)), kin.ay[kk] / 1.8, 1e-12);
    if (k + 2 < with.stations()) {
      const double dx = kin.ax[kk + 1] - kin.ax[kk], dy = kin.ay[kk + 1] - kin.ay[kk];
      jerk += 0.7 * (dx * dx + dy * dy) / (0.5 * (kin.dt[kk] + kin.dt[kk + 1]));
    }
  }
  EXPECT_NEAR(with.objective() - without.objective(), jerk, 1e-9 * (1.0 + jerk));
  Eigen::VectorXd xl, xu, gl, gu;
  with.bounds(xl, xu, gl, gu);
  EXPECT_EQ(gu(with.limit_row(0, 0)), 1.0);
  EXPECT_EQ(gl(with.limit_row(0, 1)), -1.0);
  EXPECT_EQ(gu(with.limit_row(0, 2)), 1.0);
}

TEST(Problem, MaHasNoConstraints) {
  PlanningProblem p = make_problem(Objective::ma);
  EXPECT_EQ(p.num_constraints(), 0);
  EXPECT_TRUE(p.jacobian_structure().empty());
  EXPECT_EQ(p.num_variables(), 2 * p.stations());
}

TEST(Problem, EndConditionsFixOrTieTheLastOffsets) {
  for (Objective objective : {Objective::ms, Objective::ma}) {
    Eigen::VectorXd xl, xu, gl, gu;
    PlanningProblem fixed = make_problem(objective);  // default: lane centre, heading along the lane
    fixed.bounds(xl, xu, gl, gu);
    const int n = fixed.stations();
    for (int k : {n - 2, n - 1}) EXPECT_TRUE(xl(fixed.y_index(k)) == 0.0 && xu(fixed.y_index(k)) == 0.0) << k;
    EXPECT_LT(xl(fixed.y_index(n - 3)), xu(fixed.y_index(n - 3)));

    PlanningProblem tied = make_problem(objective, "s-bend", free_offset_aligned());
    tied.bounds(xl, xu, gl, gu);
    EXPECT_LT(xl(tied.y_index(n - 1)), xu(tied.y_index(n - 1)));
    EXPECT_EQ(tied.num_constraints(), fixed.num_constraints() + 1);
    Eigen::VectorXd x = tied.initial_guess();
    x(tied.y_index(n - 2)) = 0.3, x(tied.y_index(n - 1)) = 0.1;
    tied.set_point(x.data());
    std::vector<double> g(static_cast<std::size_t>(tied.num_constraints()));
    tied.constraints(g.data());
    EXPECT_NEAR(g.back(), 0.2, 1e-15);

    EndConditions free_end;
    free_end.fix_offset = free_end.align_heading = false;
    PlanningProblem open = make_problem(objective, "s-bend", free_end);
    open.bounds(xl, xu, gl, gu);
    EXPECT_LT(xl(open.y_index(n - 1)), xu(open.y_index(n - 1)));
    EXPECT_EQ(open.num_constraints(), fixed.num_constraints());
  }
  EndConditions outside;
  outside.offset = 2.0;  // the s-bend's bounds are +-0.615 m
  try {
    make_problem(Objective::ma, "s-bend", outside);
    ADD_FAILURE() << "an end offset outside the lane was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "end.offset");
  }
}

// The checker itself: exact derivatives pass, a wrong Hessian entry is found and located.
class TinyNlp final : public Nlp {  // f = x0^2 x1, g = x0 + sin(x1)
 public:
  explicit TinyNlp(double hessian_error) : error_(hessian_error) {}
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 1; }
  void bounds(Eigen::VectorXd&, Eigen::VectorXd&, Eigen::VectorXd&, Eigen::VectorXd&) const override {}
  Eigen::VectorXd initial_guess() const override { return Eigen::Vector2d(1.0, 1.0); }
  const std::vector<MatrixEntry>& jacobian_structure() const override { return jac_; }
  const std::vector<MatrixEntry>& hessian_structure() const override { return hess_; }
  void set_point(const double* x) override { x_[0] = x[0], x_[1] = x[1]; }
  double objective() override { return x_[0] * x_[0] * x_[1]; }
  void gradient(double* g) override { g[0] = 2 * x_[0] * x_[1], g[1] = x_[0] * x_[0]; }
  void constraints(double* g) override { g[0] = x_[0] + std::sin(x_[1]); }
  void jacobian(double* v) override { v[0] = 1.0, v[1] = std::cos(x_[1]); }
  void hessian(double sigma, const double* lambda, double* v) override {
    v[0] = sigma * 2 * x_[1];             // (0, 0)
    v[1] = sigma * 2 * x_[0] + error_;    // (1, 0)
    v[2] = -lambda[0] * std::sin(x_[1]);  // (1, 1)
  }

 private:
  double error_, x_[2] = {0, 0};
  std::vector<MatrixEntry> jac_{{0, 0}, {0, 1}}, hess_{{0, 0}, {1, 0}, {1, 1}};
};

TEST(DerivativeChecker, PassesExactDerivativesAndLocatesAWrongEntry) {
  const Eigen::Vector2d x(0.8, -1.3);
  const Eigen::VectorXd lambda = Eigen::VectorXd::Constant(1, 0.6);
  TinyNlp exact(0.0);
  EXPECT_LT(check_derivatives(exact, x, lambda, 0.9).max_error(), 1e-8);
  TinyNlp wrong(0.05);
  const DerivativeReport r = check_derivatives(wrong, x, lambda, 0.9);
  EXPECT_LT(r.gradient.max_error, 1e-8);
  EXPECT_LT(r.jacobian.max_error, 1e-8);
  EXPECT_NEAR(r.hessian.max_error, 0.05 / std::max(1.0, std::abs(r.hessian.analytic)), 1e-6);
  EXPECT_EQ(std::min(r.hessian.row, r.hessian.col), 0);
  EXPECT_EQ(std::max(r.hessian.row, r.hessian.col), 1);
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
  for (KinematicsModel model : {KinematicsModel::paper, KinematicsModel::continuous})
    for (Objective objective : {Objective::ms, Objective::ma}) {
      PlanningProblem p = make_problem(objective, "s-bend", {}, false, model);
      Eigen::VectorXd x = perturbed_point(p, 8);
      p.complete_states(x);  // on the dynamics manifold
      p.set_point(x.data());
      const double f = p.objective();
      const Kinematics kin = compute_kinematics(p.waypoints(x), p.speeds(x), p.setup().previous_point, model);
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
