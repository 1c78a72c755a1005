// The MPC steering controller against independent references: its QP solver
// against an exhaustive active-set solution, its condensed QP's optimum
// against the same, and its unconstrained first command against the
// stationary LQR's (a terminal cost equal to the Riccati cost makes any
// horizon's first command the infinite-horizon one, from a Riccati recursion).
#include "calmride/tracking/controllers.hpp"
#include "mpc.hpp"
#include "qp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>

using namespace calmride;
using namespace calmride::tracking;
using internal::QpProblem;

namespace {

// Every choice of active sides (each row free, at its lower or at its upper
// bound): the feasible KKT point with non-negative multipliers. For a strictly
// convex QP it is the unique optimum.
Eigen::VectorXd exhaustive_qp(const QpProblem& p) {
  const int n = p.num_variables(), m = p.num_rows();
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x;
  std::vector<int> choice(static_cast<std::size_t>(m), 0);  // 0 free, 1 lower, 2 upper
  for (;;) {
    std::vector<int> active;
    for (int i = 0; i < m; ++i)
      if (choice[static_cast<std::size_t>(i)]) active.push_back(i);
    const int k = static_cast<int>(active.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + k, n + k);
    Eigen::VectorXd rhs(n + k);
    kkt.topLeftCorner(n, n) = p.hessian, rhs.head(n) = -p.gradient;
    for (int j = 0; j < k; ++j) {
      const int i = active[static_cast<std::size_t>(j)];
      kkt.block(n + j, 0, 1, n) = p.rows.row(i), kkt.block(0, n + j, n, 1) = p.rows.row(i).transpose();
      rhs(n + j) = choice[static_cast<std::size_t>(i)] == 1 ? p.lower(i) : p.upper(i);
    }
    const Eigen::VectorXd sol = kkt.fullPivLu().solve(rhs);
    const Eigen::VectorXd x = sol.head(n), gx = p.rows * x;
    bool ok = (kkt * sol - rhs).norm() < 1e-9;
    for (int i = 0; ok && i < m; ++i) ok = gx(i) >= p.lower(i) - 1e-9 && gx(i) <= p.upper(i) + 1e-9;
    for (int j = 0; ok && j < k; ++j) {  // G' nu = -(H x + g): nu = lambda_upper - lambda_lower in this sign
      const double nu = sol(n + j);
      ok = choice[static_cast<std::size_t>(active[static_cast<std::size_t>(j)])] == 1 ? nu <= 1e-9 : nu >= -1e-9;
    }
    const double cost = 0.5 * x.dot(p.hessian * x) + p.gradient.dot(x);
    if (ok && cost < best) best = cost, best_x = x;
    int i = 0;
    while (i < m && ++choice[static_cast<std::size_t>(i)] == 3) choice[static_cast<std::size_t>(i++)] = 0;
    if (i == m) break;
  }
  return best_x;
}

QpProblem random_qp(std::mt19937& rng, int n, int rows) {
  std::normal_distribution<double> normal;
  QpProblem p;
  p.resize(n);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n * n; ++i) a(i) = normal(rng);
  p.hessian = a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) p.gradient(i) = 3.0 * normal(rng);
  for (int r = 0; r < rows; ++r) {
    const int first = r % n, last = std::min(n - 1, first + r % 3);
    p.add_row(first, last, -0.5 - std::abs(normal(rng)), r % 4 == 3 ? internal::kQpInfinity : 0.5);
    for (int c = first; c <= last; ++c) p.rows(r, c) = normal(rng);
  }
  return p;
}

}  // namespace

// How a solve stopped: converged, at the iteration limit, or on a singular normal matrix.
TEST(Qp, SaysHowItStopped) {
  std::mt19937 rng(11);
  const QpProblem p = random_qp(rng, 4, 7);
  EXPECT_EQ(internal::solve_qp(p, Eigen::VectorXd()).status, core::MethodStatus::converged);
  internal::QpOptions short_run;
  short_run.max_iterations = 2;
  const internal::QpSolution cut = internal::solve_qp(p, Eigen::VectorXd(), short_run);
  EXPECT_EQ(cut.status, core::MethodStatus::iteration_limit);
  EXPECT_FALSE(cut.converged());
  QpProblem singular = p;
  singular.hessian = -100.0 * Eigen::MatrixXd::Identity(4, 4);  // a normal matrix no Cholesky factor exists for
  EXPECT_EQ(internal::solve_qp(singular, Eigen::VectorXd()).status, core::MethodStatus::factorisation_failed);
  EXPECT_STREQ(core::to_string(core::MethodStatus::stalled), "stalled");
}

TEST(Qp, MatchesTheExhaustiveActiveSetSolution) {
  std::mt19937 rng(7);
  int active_somewhere = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const QpProblem p = random_qp(rng, 4, 7);
    const internal::QpSolution s = internal::solve_qp(p, Eigen::VectorXd());
    ASSERT_TRUE(s.converged()) << trial;
    const Eigen::VectorXd reference = exhaustive_qp(p);
    ASSERT_EQ(reference.size(), 4) << trial;
    // Near-degenerate active sets leave the exhaustive solve a little inexact: the
    // optimum must match it closely and cost no more.
    const auto cost = [&](const Eigen::VectorXd& x) { return 0.5 * x.dot(p.hessian * x) + p.gradient.dot(x); };
    EXPECT_LT((s.x - reference).cwiseAbs().maxCoeff(), 1e-4) << trial;
    EXPECT_LE(cost(s.x), cost(reference) + 1e-7 * (1.0 + std::abs(cost(reference)))) << trial;
    // Its multipliers: stationarity with the sign convention of QpSolution.
    const Eigen::VectorXd stationarity =
        p.hessian * s.x + p.gradient - p.rows.transpose() * (s.lower_multipliers - s.upper_multipliers);
    EXPECT_LT(stationarity.cwiseAbs().maxCoeff(), 1e-7) << trial;
    active_somewhere += (s.lower_multipliers.maxCoeff() > 1e-6 || s.upper_multipliers.maxCoeff() > 1e-6);
  }
  EXPECT_GE(active_somewhere, 10);  // the trials exercise constraints, not only the unconstrained minimum
}

namespace {

struct Scene {
  scenarios::Polyline path;
  ReferenceSample ref;
  vehicle::State state;
};

// A car at `speed` on a path of curvature `kappa` (a straight or an arc), displaced `lateral` left of it.
Scene scene(double kappa, double speed, double lateral, double heading_error, double steer) {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> headings, curvatures;
  for (int i = 0; i <= 400; ++i) {
    const double s = 0.5 * i;
    points.emplace_back(kappa == 0.0 ? Eigen::Vector2d(s, 0.0)
                                     : Eigen::Vector2d(std::sin(kappa * s) / kappa, (1 - std::cos(kappa * s)) / kappa));
    headings.push_back(kappa * s), curvatures.push_back(kappa);
  }
  Scene sc{scenarios::Polyline(points, headings, curvatures), {}, {}};
  sc.ref.path = &sc.path;
  sc.ref.cog = sc.path.errors(points[20] + Eigen::Vector2d(0.0, lateral), heading_error);
  sc.ref.cog.lateral = lateral, sc.ref.cog.heading = heading_error;
  sc.ref.v = speed, sc.ref.curvature = kappa;
  sc.state.speed = speed, sc.state.steer = steer;
  return sc;
}

}  // namespace

// The condensed QP against the Riccati recursion: with the stationary Riccati
// cost as terminal cost and no constraint active, the first command of any
// horizon is the infinite-horizon LQR's, u = -K x (straight road, both models).
TEST(Mpc, UnconstrainedFirstCommandIsTheStationaryLqrs) {
  const vehicle::VehicleParams car;
  for (MpcModel model : {MpcModel::kinematic, MpcModel::dynamic}) {
    Gains gains;
    gains.mpc.model = model, gains.mpc.horizon = 25, gains.mpc.terminal = 1.0, gains.mpc.r_steer_rate = 0.0;
    internal::Mpc mpc(gains, car);
    const internal::MpcModelAt& m = mpc.model_at(12.2, gains.control_dt);
    const int n = m.n;
    Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, n);
    q(0, 0) = gains.mpc.q_lateral, q(n == 3 ? 1 : 2, n == 3 ? 1 : 2) = gains.mpc.q_heading;
    Eigen::MatrixXd p = q;  // the discrete algebraic Riccati equation by its own fixed-point iteration
    for (int i = 0; i < 20000; ++i) {
      const Eigen::RowVectorXd k = (m.b.transpose() * p * m.a) / (gains.mpc.r_steer + m.b.dot(p * m.b));
      p = q + m.a.transpose() * p * (m.a - m.b * k);
    }
    const Eigen::RowVectorXd gain = (m.b.transpose() * p * m.a) / (gains.mpc.r_steer + m.b.dot(p * m.b));
    for (const auto& [lateral, heading, steer] :
         {std::tuple{0.02, 0.0, 0.0}, {-0.01, 0.004, 0.002}, {0.0, -0.003, 0.0}}) {
      Scene sc = scene(0.0, 12.2, lateral, heading, steer);
      const double u = mpc.step(sc.ref, sc.state, gains.control_dt);
      Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
      if (n == 3) {
        x << lateral, heading, steer;
      } else {
        x << lateral, 12.2 * std::sin(heading), heading, 0.0, steer;  // e_y' measured at the car's speed
      }
      EXPECT_NEAR(u, -gain.dot(x), 1e-7) << static_cast<int>(model) << " " << lateral << " " << heading;
      EXPECT_GT(std::abs(u), 1e-4);
    }
  }
}

TEST(Mpc, ConstrainedStepsMatchTheExhaustiveSolutionAndHoldTheLimits) {
  Gains gains;
  gains.mpc.horizon = 5;  // 10 two-sided rows: 3^10 active sets
  const vehicle::VehicleParams car;
  int rate_active = 0;
  for (double lateral : {0.0, 0.3, -1.0, 2.5}) {
    Scene sc = scene(0.02, 15.0, lateral, 0.0, 0.0);
    internal::Mpc mpc(gains, car);
    const double u = mpc.step(sc.ref, sc.state, gains.control_dt);
    const QpProblem& p = mpc.last_problem();
    ASSERT_TRUE(mpc.last_solution().converged());
    const Eigen::VectorXd reference = exhaustive_qp(p);
    ASSERT_EQ(reference.size(), gains.mpc.horizon);
    const auto cost = [&](const Eigen::VectorXd& x) { return 0.5 * x.dot(p.hessian * x) + p.gradient.dot(x); };
    EXPECT_LT((mpc.last_solution().x - reference).cwiseAbs().maxCoeff(), 1e-4) << lateral;
    EXPECT_LE(cost(mpc.last_solution().x), cost(reference) + 1e-7 * (1.0 + std::abs(cost(reference)))) << lateral;
    EXPECT_NEAR(u, reference(0), 1e-4);
    const Eigen::VectorXd gx = p.rows * mpc.last_solution().x;
    for (int i = 0; i < p.num_rows(); ++i) {
      EXPECT_GE(gx(i), p.lower(i) - 1e-7) << i;
      EXPECT_LE(gx(i), p.upper(i) + 1e-7) << i;
    }
    EXPECT_LE(std::abs(u), car.max_steer);
    // The actuator's rate: |u - delta| within the margin of tau * max_steer_rate.
    EXPECT_LE(std::abs(u - sc.state.steer), car.steer_time_constant * car.max_steer_rate + 1e-9);
    rate_active += std::abs(u - sc.state.steer) > 0.85 * car.steer_time_constant * car.max_steer_rate;
  }
  EXPECT_GE(rate_active, 2);  // the large errors hit the rate limit
}

// A QP without a solution (a lateral-acceleration limit the curve itself breaks)
// is a counted fallback: the previous solution's command for the time since, or
// the last command before any solution, within the steering limit.
TEST(Mpc, AFailedSolveFallsBackAndIsCounted) {
  Gains gains;
  const vehicle::VehicleParams car;
  internal::Mpc mpc(gains, car);
  Scene sc = scene(0.02, 15.0, 0.05, 0.0, 0.05);
  const double solved = mpc.step(sc.ref, sc.state, gains.control_dt);
  ASSERT_TRUE(mpc.last_solution().converged());
  EXPECT_EQ(mpc.statistics()->fallbacks, 0);
  Gains strict = gains;
  strict.mpc.max_lateral_accel = 0.01;  // m/s^2: the arc needs v^2 kappa = 4.5 m/s^2
  internal::Mpc impossible(strict, car);
  for (int i = 0; i < 3; ++i) {
    const double u = impossible.step(sc.ref, sc.state, gains.control_dt);
    EXPECT_FALSE(impossible.last_solution().converged());
    EXPECT_TRUE(std::isfinite(u));
    EXPECT_LE(std::abs(u), car.max_steer);
  }
  EXPECT_EQ(impossible.statistics()->fallbacks, 3);
  EXPECT_EQ(impossible.statistics()->solves, 3);
  const ControllerStatistics st = *impossible.statistics();
  int counted = 0;  // every fallback says how its solve stopped, none "converged"
  for (int n : st.fallbacks_by_status) counted += n;
  EXPECT_EQ(counted, 3);
  EXPECT_EQ(st.fallbacks_by_status[static_cast<std::size_t>(core::MethodStatus::converged)], 0);
  EXPECT_NE(solved, 0.0);
}
