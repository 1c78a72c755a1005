// calmride's interior-point solver: the banded factorisation against dense
// linear algebra, small NLPs with analytic optima, failure paths, and the
// planning problem against Ipopt (the reference), integral and receding horizon.
#include "calmride/planner/banded_ldlt.hpp"
#include "calmride/planner/fallback_solver.hpp"
#include "calmride/planner/interior_point.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/core/input_error.hpp"

#include "internal/receding_hooks.hpp"
#include "test_support.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>

// Every allocation of this test program is counted (for the no-allocation test).
// The replacements pair malloc with free; GCC, seeing them inlined into library
// code, would call each free a mismatch.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> allocations{0};
}
// Every plain form (throwing, nothrow, array) is replaced, so that all of them pair
// malloc with free (AddressSanitizer checks the pairing).
void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++allocations;
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace calmride;
using namespace calmride::planner;

namespace {

// Eigenvalue signs of a symmetric matrix: the inertia a factorisation must report.
Inertia dense_inertia(const Eigen::MatrixXd& a) {
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a).eigenvalues();
  Inertia in;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    (ev(i) > 1e-10 ? in.positive : ev(i) < -1e-10 ? in.negative : in.zero) += 1;
  return in;
}

void write_band(const Eigen::MatrixXd& a, int b, BandedLdlt& f) {
  f.resize(static_cast<int>(a.rows()), b);
  f.set_zero();
  for (int j = 0; j < a.cols(); ++j)
    for (int i = j; i < std::min<int>(static_cast<int>(a.rows()), j + b + 1); ++i) f.at(i, j) = a(i, j);
}

// A random symmetric banded matrix: SPD (diagonally dominant) or indefinite.
Eigen::MatrixXd random_band(int n, int b, bool definite, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i <= std::min(n - 1, j + b); ++i) a(i, j) = a(j, i) = u(rng);
  for (int j = 0; j < n; ++j)
    a(j, j) = definite ? 2.0 * b + 1.0 + u(rng) : (u(rng) > 0 ? 1.0 : -1.0) * (2.0 * b + 1.0 + u(rng));
  return a;
}

// min f(x) s.t. g_lo <= g(x) <= g_hi, x_lo <= x <= x_hi with dense derivatives, from closures.
class SmallNlp final : public Nlp {
 public:
  int n = 0, m = 0;
  Eigen::VectorXd x_lo, x_hi, g_lo, g_hi;
  std::function<double(const Eigen::VectorXd&)> f;
  std::function<Eigen::VectorXd(const Eigen::VectorXd&)> grad, g;
  std::function<Eigen::MatrixXd(const Eigen::VectorXd&)> jac;
  std::function<Eigen::MatrixXd(const Eigen::VectorXd&, double, const Eigen::VectorXd&)> hess;

  void finish() {
    for (int r = 0; r < m; ++r)
      for (int c = 0; c < n; ++c) jac_structure_.push_back({r, c});
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) hess_structure_.push_back({r, c});
  }
  int num_variables() const override { return n; }
  int num_constraints() const override { return m; }
  void bounds(Eigen::VectorXd& xl, Eigen::VectorXd& xu, Eigen::VectorXd& gl, Eigen::VectorXd& gu) const override {
    xl = x_lo, xu = x_hi, gl = g_lo, gu = g_hi;
  }
  Eigen::VectorXd initial_guess() const override { return Eigen::VectorXd::Zero(n); }
  const std::vector<MatrixEntry>& jacobian_structure() const override { return jac_structure_; }
  const std::vector<MatrixEntry>& hessian_structure() const override { return hess_structure_; }
  void set_point(const double* x) override { x_ = Eigen::Map<const Eigen::VectorXd>(x, n); }
  double objective() override { return f(x_); }
  void gradient(double* out) override { Eigen::Map<Eigen::VectorXd>(out, n) = grad(x_); }
  void constraints(double* out) override {
    if (m) Eigen::Map<Eigen::VectorXd>(out, m) = g(x_);
  }
  void jacobian(double* out) override {
    const Eigen::MatrixXd j = jac(x_);
    std::size_t e = 0;
    for (int r = 0; r < m; ++r)
      for (int c = 0; c < n; ++c) out[e++] = j(r, c);
  }
  void hessian(double sigma, const double* lambda, double* out) override {
    const Eigen::MatrixXd h =
        hess(x_, sigma, m ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(lambda, m)) : Eigen::VectorXd());
    std::size_t e = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) out[e++] = h(r, c);
  }

 private:
  Eigen::VectorXd x_;
  std::vector<MatrixEntry> jac_structure_, hess_structure_;
};

constexpr double kInf = 1e20;

// Projection of t onto the simplex {x >= 0, sum x = 1}: the QP min |x - t|^2 there.
SmallNlp simplex_projection(const Eigen::VectorXd& t) {
  SmallNlp p;
  p.n = static_cast<int>(t.size()), p.m = 1;
  p.x_lo = Eigen::VectorXd::Zero(p.n), p.x_hi = Eigen::VectorXd::Constant(p.n, kInf);
  p.g_lo = p.g_hi = Eigen::VectorXd::Ones(1);
  p.f = [t](const Eigen::VectorXd& x) { return (x - t).squaredNorm(); };
  p.grad = [t](const Eigen::VectorXd& x) { return Eigen::VectorXd(2.0 * (x - t)); };
  p.g = [](const Eigen::VectorXd& x) { return Eigen::VectorXd::Constant(1, x.sum()); };
  p.jac = [n = p.n](const Eigen::VectorXd&) { return Eigen::MatrixXd(Eigen::MatrixXd::Ones(1, n)); };
  p.hess = [n = p.n](const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&) {
    return Eigen::MatrixXd(2.0 * sigma * Eigen::MatrixXd::Identity(n, n));
  };
  p.finish();
  return p;
}

// The sorting algorithm for the same projection: x = max(t - theta, 0).
Eigen::VectorXd simplex_projection_by_sorting(const Eigen::VectorXd& t) {
  std::vector<double> u(t.data(), t.data() + t.size());
  std::sort(u.rbegin(), u.rend());
  double sum = 0.0, theta = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    sum += u[k];
    const double candidate = (sum - 1.0) / static_cast<double>(k + 1);
    if (u[k] - candidate > 0.0) theta = candidate;
  }
  return (t.array() - theta).max(0.0).matrix();
}

SolverOptions tight() {
  SolverOptions o;
  o.tolerance = 1e-10;
  return o;
}

}  // namespace

TEST(BandedLdlt, SolvesAndCountsInertiaLikeDenseAlgebra) {
  std::mt19937 rng(7);
  for (int n : {1, 2, 9, 40})
    for (int b : {0, 1, 3, 8})
      for (bool definite : {true, false}) {
        const Eigen::MatrixXd a = random_band(n, b, definite, rng);
        BandedLdlt f;
        write_band(a, b, f);
        const Inertia in = f.factor();
        const Inertia ref = dense_inertia(a);
        EXPECT_EQ(in.positive, ref.positive) << n << " " << b;
        EXPECT_EQ(in.negative, ref.negative) << n << " " << b;
        EXPECT_EQ(in.zero, 0);
        Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0), x = rhs;
        f.solve(x);
        EXPECT_LT((a * x - rhs).norm(), 1e-10 * (1.0 + rhs.norm())) << n << " " << b;
        EXPECT_LT((x - a.fullPivLu().solve(rhs)).norm(), 1e-9 * (1.0 + x.norm()));
      }
}

TEST(BandedLdlt, TwoByTwoPivotsFactorWhatOneByOnePivotsCannot) {
  // A chain of stages [x, c, w]: state x with no curvature of its own (h_xx = 0)
  // defined by row c (coefficient 1 on x), and a variable w coupled to both. The
  // 1x1 pivot on x is zero; the pair (x, c) is the block [0 1; 1 0].
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int stages : {1, 4, 25}) {
    const int n = 3 * stages;
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    std::vector<char> pairs(static_cast<std::size_t>(n), 0);
    for (int k = 0; k < stages; ++k) {
      const int x = 3 * k, c = x + 1, w = x + 2;
      a(c, x) = a(x, c) = 1.0;
      a(w, w) = 2.0 + u(rng);
      a(w, c) = a(c, w) = u(rng);
      if (k + 1 < stages) a(x + 3, w) = a(w, x + 3) = u(rng), a(x + 4, w) = a(w, x + 4) = u(rng);
      pairs[static_cast<std::size_t>(x)] = 1;
    }
    BandedLdlt plain;
    write_band(a, 2, plain);
    EXPECT_GT(plain.factor().zero, 0);
    BandedLdlt paired;
    paired.resize(n, 2);
    paired.set_pairs(pairs);
    for (int j = 0; j < n; ++j)
      for (int i = j; i < std::min(n, j + 3); ++i) paired.at(i, j) = a(i, j);
    const Inertia in = paired.factor(), ref = dense_inertia(a);
    EXPECT_EQ(in.zero, 0);
    EXPECT_EQ(in.positive, ref.positive);
    EXPECT_EQ(in.negative, ref.negative);
    Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(n, 1.0, -2.0), x = rhs;
    paired.solve(x);
    EXPECT_LT((a * x - rhs).norm(), 1e-10 * (1.0 + rhs.norm())) << stages;
  }
}

TEST(BandedLdlt, KktInertiaNeedsCorrectionWhenTheHessianIsIndefiniteOnTheNullSpace) {
  // [H J^T; J 0] with H = diag(1, -1, 1) and J = [1 0 0]: H on the null space of J is
  // diag(-1, 1), so the inertia is (2, 2) not (3, 1) until H + dw I is positive there (dw > 1).
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(4, 4);
  k.diagonal() << 1.0, -1.0, 1.0, 0.0;
  k(3, 0) = k(0, 3) = 1.0;
  std::vector<std::pair<double, bool>> cases{{0.0, false}, {0.5, false}, {2.0, true}};
  for (const auto& [dw, right] : cases) {
    Eigen::MatrixXd shifted = k;
    for (int i = 0; i < 3; ++i) shifted(i, i) += dw;
    BandedLdlt f;
    write_band(shifted, 3, f);
    const Inertia in = f.factor(), ref = dense_inertia(shifted);
    EXPECT_EQ(in.positive, ref.positive) << dw;
    EXPECT_EQ(in.negative, ref.negative) << dw;
    EXPECT_EQ(in.positive == 3 && in.negative == 1, right) << dw;
  }
}

TEST(BandedLdlt, CountsAZeroPivotOfASingularMatrix) {
  Eigen::MatrixXd a(3, 3);
  a << 1, 1, 0, 1, 1, 0, 0, 0, 2;  // rows 0 and 1 equal
  BandedLdlt f;
  write_band(a, 2, f);
  EXPECT_EQ(f.factor().zero, 1);
}

TEST(InteriorPoint, ConvexQpReachesTheAnalyticOptimumWithActiveBounds) {
  const Eigen::VectorXd t = (Eigen::VectorXd(6) << 0.9, -0.3, 0.4, 0.05, 1.2, -2.0).finished();
  SmallNlp qp = simplex_projection(t);
  const SolveResult r = InteriorPointSolver{}.solve(qp, Eigen::VectorXd::Constant(6, 5.0), tight());
  ASSERT_TRUE(r.converged()) << r.message;
  const Eigen::VectorXd expected = simplex_projection_by_sorting(t);
  EXPECT_LT((r.x - expected).lpNorm<Eigen::Infinity>(), 1e-8);
  // KKT: 2 (x - t) + lambda - z_L = 0 with z_L > 0 exactly where x_i = 0.
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(2.0 * (r.x(i) - t(i)) + r.multipliers(0) - r.bound_lower(i), 0.0, 1e-7);
    if (expected(i) == 0.0) {
      EXPECT_GT(r.bound_lower(i), 1e-3);
    }
    EXPECT_GE(r.bound_lower(i), 0.0);
  }
  EXPECT_GE(r.iterations, 2);
}

TEST(InteriorPoint, InequalityRowFromAnInfeasibleStart) {
  // min (x - 2)^2 + (y - 1)^2 s.t. x + y <= 2, y >= -1: the projection (1.5, 0.5).
  SmallNlp p;
  p.n = 2, p.m = 1;
  p.x_lo = Eigen::Vector2d(-kInf, -1.0), p.x_hi = Eigen::Vector2d(kInf, kInf);
  p.g_lo = Eigen::VectorXd::Constant(1, -kInf), p.g_hi = Eigen::VectorXd::Constant(1, 2.0);
  p.f = [](const Eigen::VectorXd& x) { return std::pow(x(0) - 2.0, 2) + std::pow(x(1) - 1.0, 2); };
  p.grad = [](const Eigen::VectorXd& x) { return Eigen::VectorXd(Eigen::Vector2d(2 * (x(0) - 2), 2 * (x(1) - 1))); };
  p.g = [](const Eigen::VectorXd& x) { return Eigen::VectorXd::Constant(1, x(0) + x(1)); };
  p.jac = [](const Eigen::VectorXd&) { return Eigen::MatrixXd(Eigen::MatrixXd::Ones(1, 2)); };
  p.hess = [](const Eigen::VectorXd&, double s, const Eigen::VectorXd&) {
    return Eigen::MatrixXd(2.0 * s * Eigen::MatrixXd::Identity(2, 2));
  };
  p.finish();
  const SolveResult r = InteriorPointSolver{}.solve(p, Eigen::Vector2d(10.0, -10.0), tight());
  ASSERT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(r.x(0), 1.5, 1e-8);
  EXPECT_NEAR(r.x(1), 0.5, 1e-8);
  EXPECT_NEAR(r.multipliers(0), 1.0, 1e-7);  // L = f + lambda g: 2 (x - 2) + lambda = 0
}

TEST(InteriorPoint, NonconvexEqualityNeedsInertiaCorrectionAndReachesTheMinimum) {
  // min x + y s.t. x^2 + y^2 = 2: minimum (-1, -1), maximum (1, 1). From near the
  // maximum the Lagrangian's Hessian starts indefinite on the constraint's tangent.
  SmallNlp p;
  p.n = 2, p.m = 1;
  p.x_lo = Eigen::Vector2d::Constant(-kInf), p.x_hi = Eigen::Vector2d::Constant(kInf);
  p.g_lo = p.g_hi = Eigen::VectorXd::Constant(1, 2.0);
  p.f = [](const Eigen::VectorXd& x) { return x.sum(); };
  p.grad = [](const Eigen::VectorXd&) { return Eigen::VectorXd(Eigen::Vector2d(1.0, 1.0)); };
  p.g = [](const Eigen::VectorXd& x) { return Eigen::VectorXd::Constant(1, x.squaredNorm()); };
  p.jac = [](const Eigen::VectorXd& x) { return Eigen::MatrixXd(2.0 * x.transpose()); };
  p.hess = [](const Eigen::VectorXd&, double, const Eigen::VectorXd& l) {
    return Eigen::MatrixXd(2.0 * l(0) * Eigen::MatrixXd::Identity(2, 2));
  };
  p.finish();
  const SolveResult r = InteriorPointSolver{}.solve(p, Eigen::Vector2d(1.1, 0.9), tight());
  ASSERT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(r.x(0), -1.0, 1e-8);
  EXPECT_NEAR(r.x(1), -1.0, 1e-8);
  EXPECT_NEAR(r.multipliers(0), 0.5, 1e-7);
}

TEST(InteriorPoint, FailuresEndWithACleanStatus) {
  // x^2 = -1 has no solution: the solve stops, unusable, without hanging.
  SmallNlp p;
  p.n = 1, p.m = 1;
  p.x_lo = Eigen::VectorXd::Constant(1, -kInf), p.x_hi = Eigen::VectorXd::Constant(1, kInf);
  p.g_lo = p.g_hi = Eigen::VectorXd::Constant(1, -1.0);
  p.f = [](const Eigen::VectorXd& x) { return x(0); };
  p.grad = [](const Eigen::VectorXd&) { return Eigen::VectorXd::Ones(1); };
  p.g = [](const Eigen::VectorXd& x) { return Eigen::VectorXd::Constant(1, x(0) * x(0)); };
  p.jac = [](const Eigen::VectorXd& x) { return Eigen::MatrixXd::Constant(1, 1, 2.0 * x(0)); };
  p.hess = [](const Eigen::VectorXd&, double, const Eigen::VectorXd& l) {
    return Eigen::MatrixXd::Constant(1, 1, 2.0 * l(0));
  };
  p.finish();
  SolverOptions o;
  o.max_iterations = 200;
  const SolveResult r = InteriorPointSolver{}.solve(p, Eigen::VectorXd::Constant(1, 0.5), o);
  EXPECT_FALSE(r.usable());
  EXPECT_FALSE(r.details.status.empty());
  EXPECT_EQ(r.x.size(), 1);

  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(5, -1.0, 1.0);
  SmallNlp qp = simplex_projection(t);
  o.max_iterations = 1;
  const SolveResult limited = InteriorPointSolver{}.solve(qp, Eigen::VectorXd::Constant(5, 3.0), o);
  EXPECT_EQ(limited.status, SolveStatus::iteration_limit);
  EXPECT_EQ(limited.iterations, 1);
}

TEST(InteriorPoint, MatchesIpoptOnTheIntegralPlanningProblem) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  for (Objective objective : {Objective::ms, Objective::ma})
    for (double weight : {1.0, 30.0}) {  // at W = 30 the speed bounds are active
      const PlannerOptions options = test::options_for(objective, weight);
      const Plan ref = plan_integral(route, options, IpoptSolver{});
      const Plan own = plan_integral(route, options, InteriorPointSolver{});
      ASSERT_TRUE(ref.solver.success);
      ASSERT_TRUE(own.solver.success) << own.solver.message;
      EXPECT_NEAR(own.solver.objective, ref.solver.objective, 1e-6 * std::abs(ref.solver.objective))
          << to_string(objective);
      EXPECT_NEAR(own.travel_time(), ref.travel_time(), 1e-3);
      ASSERT_EQ(own.rows.size(), ref.rows.size());
      for (std::size_t i = 0; i < own.rows.size(); ++i) {
        EXPECT_NEAR(own.rows[i].offset, ref.rows[i].offset, 1e-4);
        EXPECT_NEAR(own.rows[i].v, ref.rows[i].v, 1e-4);
      }
    }
}

// A tolerance below rounding: the solve stops "acceptable" within two iterations of
// reaching its rounding floor (not Ipopt's 15 acceptable iterations), at the plan the
// reachable tolerance gives.
TEST(InteriorPoint, ATolerancePastRoundingStopsAtTheFloorWithTheSamePlan) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlannerOptions options = test::options_for(objective, 2.0);
    const Plan reachable = plan_integral(route, options, InteriorPointSolver{});
    ASSERT_TRUE(reachable.solver.success) << reachable.solver.message;
    options.solver.tolerance = 1e-17;
    const Plan floor = plan_integral(route, options, InteriorPointSolver{});
    ASSERT_TRUE(floor.solver.success) << floor.solver.message;
    EXPECT_EQ(floor.solver.status, "Solved_To_Acceptable_Level");
    EXPECT_LE(floor.solver.iterations, reachable.solver.iterations + 6) << to_string(objective);
    EXPECT_NEAR(floor.solver.objective, reachable.solver.objective, 1e-8 * std::abs(reachable.solver.objective));
  }
}

TEST(InteriorPoint, SpeedBoundsActiveAtHighWeightCarryPositiveMultipliers) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  PlanningProblem problem(integral_setup(route, test::options_for(Objective::ma, 30.0)));
  const SolveResult r = InteriorPointSolver{}.solve(problem, problem.initial_guess(), tight());
  ASSERT_TRUE(r.converged()) << r.message;
  Eigen::VectorXd xl, xu, gl, gu;
  problem.bounds(xl, xu, gl, gu);
  int active = 0;
  for (int k = 1; k < problem.stations(); ++k) {
    const int i = problem.v_index(k);
    if (xl(i) < xu(i) && xu(i) - r.x(i) < 1e-6) {  // fixed speeds (the final one) have no multiplier here
      ++active;
      EXPECT_GT(r.bound_upper(i), 1e-4) << k;
    }
  }
  EXPECT_GT(active, 0);
}

TEST(InteriorPoint, ARecedingHorizonStepWithActiveSpeedBoundsMatchesIpopt) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlanningProblem problem(horizon_setup(route, route_start(route, KinematicsModel::continuous),
                                          test::options_for(objective, 30.0), receding_options_from(3.0, 0.2)));
    SolverOptions o;
    o.tolerance = 1e-9;
    const SolveResult ref = IpoptSolver{}.solve(problem, problem.initial_guess(), o);
    const SolveResult own = InteriorPointSolver{}.solve(problem, problem.initial_guess(), o);
    ASSERT_TRUE(ref.converged());
    ASSERT_TRUE(own.converged()) << own.message;
    EXPECT_NEAR(own.objective, ref.objective, 1e-8 * std::abs(ref.objective));
    EXPECT_LT((own.x - ref.x).lpNorm<Eigen::Infinity>(), 1e-5);
    Eigen::VectorXd xl, xu, gl, gu;
    problem.bounds(xl, xu, gl, gu);
    int active = 0;
    for (int k = 1; k < problem.stations(); ++k) {
      const int i = problem.v_index(k);
      if (xl(i) < xu(i) && xu(i) - own.x(i) < 1e-6) {
        ++active;
        EXPECT_NEAR(own.bound_upper(i), ref.bound_upper(i), 1e-4 * (1.0 + std::abs(ref.bound_upper(i)))) << k;
      }
    }
    EXPECT_GT(active, 0) << to_string(objective);
  }
}

TEST(InteriorPoint, IsDeterministicAndItsStructureCacheChangesNothing) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  PlanningProblem problem(integral_setup(route, test::options_for(Objective::ms, 2.0)));
  const InteriorPointSolver reused;
  const SolveResult a = reused.solve(problem, problem.initial_guess(), SolverOptions{});
  const SolveResult b = reused.solve(problem, problem.initial_guess(), SolverOptions{});  // cached structure
  const SolveResult c = InteriorPointSolver{}.solve(problem, problem.initial_guess(), SolverOptions{});
  ASSERT_TRUE(a.converged());
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_TRUE(a.x == b.x);  // bit for bit
  EXPECT_TRUE(a.x == c.x);
  EXPECT_TRUE(a.multipliers == c.multipliers);
}

TEST(InteriorPoint, IterationsAllocateNothing) {
  // Two solves of one problem shape that stop after 3 and after 9 iterations make
  // the same number of allocations: all of them are per solve, none per iteration.
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlannerOptions options = test::options_for(objective, 1.0);
    options.constraints.max_accel = 1.4;  // inequality rows and slacks too
    PlanningProblem problem(integral_setup(route, options));
    const Eigen::VectorXd x0 = problem.initial_guess();
    const InteriorPointSolver solver;
    SolverOptions o;
    solver.solve(problem, x0, o);  // builds the cached structure
    long counts[2];
    int iterations[2];
    for (int i = 0; i < 2; ++i) {
      o.max_iterations = i == 0 ? 3 : 9;
      const long before = allocations.load();
      const SolveResult r = solver.solve(problem, x0, o);
      counts[i] = allocations.load() - before;
      iterations[i] = r.iterations;
    }
    EXPECT_EQ(iterations[0], 3);
    EXPECT_EQ(iterations[1], 9);
    EXPECT_EQ(counts[0], counts[1]) << to_string(objective);
  }
}

TEST(InteriorPoint, RecedingHorizonMatchesIpoptStepByStep) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const RecedingOptions rh = receding_options_from(3.0, 0.2);
    const Plan ref = plan_receding(route, test::options_for(objective, 2.0), rh, IpoptSolver{});
    const Plan own = plan_receding(route, test::options_for(objective, 2.0), rh, InteriorPointSolver{});
    ASSERT_EQ(own.receding->fallbacks, 0);
    ASSERT_EQ(own.rows.size(), ref.rows.size());
    EXPECT_NEAR(own.travel_time(), ref.travel_time(), 1e-3);
    EXPECT_NEAR(own.solver.objective, ref.solver.objective, 1e-5 * ref.solver.objective);
    for (std::size_t i = 0; i < own.rows.size(); ++i) {
      EXPECT_NEAR(own.rows[i].offset, ref.rows[i].offset, 1e-3);
      EXPECT_NEAR(own.rows[i].v, ref.rows[i].v, 1e-3);
    }
  }
}

TEST(InteriorPoint, InjectedStepFailuresTakeTheRecedingHorizonFallback) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  internal::RecedingHooks hooks;
  hooks.inject_failures = {3, 4, 10};  // an iteration limit of 1
  const Plan plan = internal::plan_receding(route, test::options_for(Objective::ms, 1.0),
                                            receding_options_from(3.0, 0.2), InteriorPointSolver{}, hooks);
  EXPECT_EQ(plan.receding->fallbacks, 3);
  EXPECT_EQ(plan.receding->fallback_steps, (std::vector<int>{3, 4, 10}));
  EXPECT_EQ(plan.rows.back().s, route.length());
}

namespace {
class AlwaysFails final : public NlpSolver {
 protected:
  SolveResult do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions&, const Duals*) const override {
    SolveResult r;
    r.details = {"broken", "Error_In_Step_Computation"};
    r.x = x0;
    (void)nlp;
    return r;
  }
};
}  // namespace

TEST(FallbackSolver, HandsFailedSolvesToTheSecondSolverAndSaysSo) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const AlwaysFails broken;
  const IpoptSolver ipopt;
  const FallbackSolver solver(broken, ipopt);
  const RecedingOptions rh = receding_options_from(3.0, 0.5);
  const Plan plan = plan_receding(route, test::options_for(Objective::ma, 1.0), rh, solver);
  const Plan ref = plan_receding(route, test::options_for(Objective::ma, 1.0), rh, ipopt);
  EXPECT_EQ(plan.receding->fallbacks, 0);
  EXPECT_EQ(plan.receding->solver_fallbacks, plan.receding->steps);
  EXPECT_EQ(plan.travel_time(), ref.travel_time());
}

TEST(SolverChoice, ReadFromPlannerOptionsWithClearErrors) {
  PlannerOptions o;
  apply_options_json(nlohmann::json::parse(R"({"solver": {"name": "calmride", "tolerance": 1e-7}})"), "opts.json", o);
  EXPECT_EQ(o.solver_choice, SolverChoice::calmride);
  EXPECT_EQ(o.solver.tolerance, 1e-7);
  try {
    apply_options_json(nlohmann::json::parse(R"({"solver": {"name": "snopt"}})"), "opts.json", o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("opts.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("solver.name"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("snopt"), std::string::npos);
  }
}
