// The Ipopt adapter: structure and values without running Ipopt, Ipopt's own
// derivative checker, convergence, failure reporting and the target-time search.
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/core/input_error.hpp"

#include "test_support.hpp"
#include "tnlp_adapter.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace calmride;
using namespace calmride::planner;

namespace {

PlannerOptions options_for(Objective objective, double weight = 1.0) { return test::options_for(objective, weight); }

}  // namespace

TEST(TnlpAdapter, ForwardsStructureBoundsAndValuesWithoutSolving) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  PlanningProblem problem(integral_setup(route, options_for(Objective::ms)));
  const Eigen::VectorXd x0 = problem.initial_guess();
  Ipopt::SmartPtr<internal::TnlpAdapter> adapter = new internal::TnlpAdapter(problem, x0);
  Ipopt::Index n, m, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  ASSERT_TRUE(adapter->get_nlp_info(n, m, nnz_jac, nnz_h, style));
  EXPECT_EQ(n, problem.num_variables());
  EXPECT_EQ(m, problem.num_constraints());
  EXPECT_EQ(nnz_jac, static_cast<Ipopt::Index>(problem.jacobian_structure().size()));
  EXPECT_EQ(nnz_h, static_cast<Ipopt::Index>(problem.hessian_structure().size()));
  EXPECT_EQ(style, Ipopt::TNLP::C_STYLE);

  std::vector<double> xl(n), xu(n), gl(m), gu(m);
  ASSERT_TRUE(adapter->get_bounds_info(n, xl.data(), xu.data(), m, gl.data(), gu.data()));
  EXPECT_EQ(xl[problem.v_index(0)], route.scenario().initial_speed);

  std::vector<double> start(n);
  ASSERT_TRUE(adapter->get_starting_point(n, true, start.data(), false, nullptr, nullptr, m, false, nullptr));
  for (int i = 0; i < n; ++i) EXPECT_EQ(start[i], x0(i));

  std::vector<Ipopt::Index> rows(nnz_jac), cols(nnz_jac);
  ASSERT_TRUE(adapter->eval_jac_g(n, nullptr, false, m, nnz_jac, rows.data(), cols.data(), nullptr));
  for (Ipopt::Index e = 0; e < nnz_jac; ++e) {
    EXPECT_EQ(rows[e], problem.jacobian_structure()[e].row);
    EXPECT_EQ(cols[e], problem.jacobian_structure()[e].col);
  }
  std::vector<Ipopt::Index> hrows(nnz_h), hcols(nnz_h);
  ASSERT_TRUE(adapter->eval_h(n, nullptr, false, 1.0, m, nullptr, false, nnz_h, hrows.data(), hcols.data(), nullptr));
  for (Ipopt::Index e = 0; e < nnz_h; ++e) EXPECT_GE(hrows[e], hcols[e]);

  double f = 0.0;
  ASSERT_TRUE(adapter->eval_f(n, x0.data(), true, f));
  problem.set_point(x0.data());
  EXPECT_EQ(f, problem.objective());
  std::vector<double> g(m);
  ASSERT_TRUE(adapter->eval_g(n, x0.data(), false, m, g.data()));
  for (double v : g) EXPECT_NEAR(v, 0.0, 1e-12);  // the initial guess satisfies the dynamics
}

TEST(IpoptSolver, DerivativeCheckerReportsNoErrors) {
  // Small on purpose: the second-order checker costs one Hessian column per variable.
  const nlohmann::json j = {{"name", "small"},
                            {"start", {{"x", 0}, {"y", 0}, {"heading_deg", 10}}},
                            {"vehicle_width", 1.8},
                            {"station_spacing", 2.0},
                            {"initial_speed_kmh", 40},
                            {"segments", nlohmann::json::array({{{"type", "line"}, {"length", 10}},
                                                                {{"type", "arc"}, {"radius", 30}, {"angle_deg", -40}},
                                                                {{"type", "line"}, {"length", 10}}})}};
  const scenarios::Route route(scenarios::parse_scenario(j, "small"));
  const IpoptSolver solver;
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlanningProblem problem(integral_setup(route, options_for(objective)));
    SolverOptions so;
    so.derivative_test = true;
    so.max_iterations = 1;
    so.output_file = (test::scratch_dir() / (std::string("dercheck_") + to_string(objective) + ".txt")).string();
    solver.solve(problem, problem.initial_guess(), so);
    std::ifstream in(so.output_file);
    std::stringstream log;
    log << in.rdbuf();
    const std::string text = log.str();
    EXPECT_NE(text.find("Starting derivative checker for second derivatives"), std::string::npos)
        << to_string(objective);
    EXPECT_NE(text.find("No errors detected by derivative checker"), std::string::npos) << to_string(objective) << "\n"
                                                                                        << text.substr(0, 4000);
  }
}

TEST(IpoptSolver, ConvergesOnASmallScenarioWithFeasibleDynamics) {
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  const IpoptSolver solver;
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlanningProblem problem(integral_setup(route, options_for(objective)));
    const Eigen::VectorXd x0 = problem.initial_guess();
    problem.set_point(x0.data());
    const double f0 = problem.objective();
    const SolveResult r = solver.solve(problem, x0, SolverOptions{});
    ASSERT_TRUE(r.converged()) << r.details.status;
    EXPECT_EQ(r.details.solver, "ipopt");
    EXPECT_EQ(r.details.status, "Solve_Succeeded");
    EXPECT_GT(r.iterations, 0);
    EXPECT_LT(r.objective, f0);
    problem.set_point(r.x.data());
    std::vector<double> g(static_cast<std::size_t>(problem.num_constraints()));
    problem.constraints(g.data());
    for (double v : g) EXPECT_NEAR(v, 0.0, 1e-6);
    Eigen::VectorXd xl, xu, gl, gu;
    problem.bounds(xl, xu, gl, gu);
    EXPECT_TRUE(((r.x.array() >= xl.array() - 1e-8) && (r.x.array() <= xu.array() + 1e-8)).all());
  }
}

TEST(IpoptSolver, IterationLimitIsReportedAsFailure) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  PlannerOptions o = options_for(Objective::ms);
  o.solver.max_iterations = 1;
  PlanningProblem problem(integral_setup(route, o));
  const SolveResult r = IpoptSolver{}.solve(problem, problem.initial_guess(), o.solver);
  EXPECT_EQ(r.status, SolveStatus::iteration_limit);
  EXPECT_FALSE(r.converged());
  EXPECT_FALSE(r.usable());
  EXPECT_STREQ(to_string(r.status), "iteration_limit");
  const Plan plan = plan_integral(route, o, IpoptSolver{});
  EXPECT_FALSE(plan.solver.success);
  EXPECT_EQ(plan.solver.status, "Maximum_Iterations_Exceeded");
  EXPECT_NE(plan.solver.message.find("Maximum_Iterations_Exceeded"), std::string::npos);
}

TEST(IntegralPlanner, StraightRoadAtTheSpeedLimitStaysThere) {
  // Analytic optimum: starting at the limit on a straight, any slowing costs
  // time and acceleration, so the plan is constant speed on the centre line.
  const nlohmann::json j = {{"name", "straight"},
                            {"start", {{"x", 0}, {"y", 0}, {"heading_deg", 0}}},
                            {"vehicle_width", 1.8},
                            {"station_spacing", 2.0},
                            {"speed_limit_kmh", 50},
                            {"initial_speed_kmh", 50},
                            {"segments", nlohmann::json::array({{{"type", "line"}, {"length", 100}}})}};
  const scenarios::Route route(scenarios::parse_scenario(j, "straight"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const Plan plan = plan_integral(route, options_for(objective), IpoptSolver{});
    ASSERT_TRUE(plan.solver.success);
    for (const PlanRow& r : plan.rows) {
      EXPECT_NEAR(r.v, 50.0 / 3.6, 1e-5);
      EXPECT_NEAR(r.offset, 0.0, 1e-5);
    }
    EXPECT_NEAR(plan.travel_time(), 100.0 / (50.0 / 3.6), 1e-4);
    EXPECT_NEAR(plan.metrics.d_ma, 0.0, 1e-8);
  }
}

TEST(IntegralPlanner, TargetTimeSearchHitsTheRequestedTravelTime) {
  const scenarios::Route route(scenarios::load_scenario("urban-corner"));
  const IpoptSolver solver;
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlannerOptions o = options_for(objective);
    const Plan fast = plan_integral(route, options_for(objective, 50.0), solver);
    const Plan slow = plan_integral(route, options_for(objective, 0.5), solver);
    const double target = 0.5 * (fast.travel_time() + slow.travel_time());
    const Plan plan = plan_for_target_time(route, o, target, solver);
    EXPECT_TRUE(plan.solver.success) << plan.solver.message;
    EXPECT_NEAR(plan.travel_time(), target, 0.1);
    EXPECT_GT(plan.weight, 0.5);
    EXPECT_LT(plan.weight, 50.0);
    EXPECT_GE(plan.solver.solves, 2);
    ASSERT_TRUE(plan.target_time.has_value());
  }
}

TEST(IntegralPlanner, UnreachableTargetTimeIsAnInputError) {
  const scenarios::Route route(scenarios::load_scenario("urban-corner"));
  // 120 m at <= 30 km/h cannot take less than 14.4 s.
  EXPECT_THROW(plan_for_target_time(route, options_for(Objective::ma), 10.0, IpoptSolver{}), InputError);
}

TEST(IntegralPlanner, ObjectiveValueMatchesTheReportedMetrics) {
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const Plan plan = plan_integral(route, options_for(objective, 2.0), IpoptSolver{});
    ASSERT_TRUE(plan.solver.success);
    const double d = objective == Objective::ms ? plan.metrics.d_ms : plan.metrics.d_ma;
    // The jerk term from the rows: w sum |a_{k+1} - a_k|^2 / ((dt_k + dt_{k+1}) / 2).
    double jerk = 0.0;
    for (std::size_t k = 0; k + 2 < plan.rows.size(); ++k) {
      const PlanRow &a = plan.rows[k], &b = plan.rows[k + 1];
      jerk += (std::pow(b.ax - a.ax, 2) + std::pow(b.ay - a.ay, 2)) / (0.5 * (a.dt + b.dt));
    }
    EXPECT_EQ(plan.jerk_weight, kDefaultJerkWeight);
    EXPECT_NEAR(plan.solver.objective, d + 2.0 * plan.travel_time() + plan.jerk_weight * jerk,
                1e-6 * plan.solver.objective);
  }
}

namespace {
// A road that starts in a left arc (R 60 m) and ends in a right one (R 80 m), at 40 km/h.
scenarios::Route curved_ends_route() {
  const nlohmann::json j = {
      {"name", "curved-ends"},
      {"start", {{"x", 0}, {"y", 0}, {"heading_deg", 0}}},
      {"vehicle_width", 1.8},
      {"lane_width", 3.5},
      {"station_spacing", 2.0},
      {"speed_limit_kmh", 60},
      {"initial_speed_kmh", 40},
      {"segments", nlohmann::json::array({{{"type", "arc"}, {"radius", 60}, {"angle_deg", 40}},
                                          {{"type", "line"}, {"length", 40}},
                                          {{"type", "arc"}, {"radius", 80}, {"angle_deg", -50}}})}};
  return scenarios::Route(scenarios::parse_scenario(j, "curved-ends"));
}
}  // namespace

// Smooth ends (docs/PLANNER.md): the default plan leaves with the car's heading and
// curvature (here the lane's at the start) and ends on the lane centre with the
// lane's heading and curvature; no single-segment spike next to either end. The
// paper's MS on the same road leaves spikes of several m/s^2 at both ends.
TEST(IntegralPlanner, ContinuousPlansStartAndEndWithTheLane) {
  const scenarios::Route route = curved_ends_route();
  const scenarios::CentrePoint start = route.at(0.0), end = route.at(route.length());
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const Plan plan = plan_integral(route, options_for(objective, 3.0), IpoptSolver{});
    ASSERT_TRUE(plan.solver.success);
    const std::size_t n = plan.rows.size();
    const PlanRow &first = plan.rows.front(), &last = plan.rows[n - 2];
    EXPECT_NEAR(first.heading, start.heading, 1e-9);
    EXPECT_NEAR(first.curvature, start.curvature, 1e-9);
    EXPECT_NEAR(first.ay, first.v * first.v / 60.0, 1e-6);
    for (std::size_t k = n - 3; k < n; ++k) EXPECT_EQ(plan.rows[k].offset, 0.0);
    EXPECT_NEAR(last.curvature, -1.0 / 80.0, 1e-5);  // the circle through three lane-centre points of the arc
    EXPECT_NEAR(last.ay, -last.v * last.v / 80.0, 1e-3);
    EXPECT_NEAR(plan.rows.back().heading, end.heading, 1e-4);
    // No single-segment spike: no segment next to either end stands out from both neighbours.
    // (MS ramps up by 0.48 m/s^2 over its second segment to cut the first curve; MA by 0.13.)
    const auto spike = [&](std::size_t k) {
      const double before = plan.rows[k].ay - plan.rows[k - 1].ay, after = plan.rows[k].ay - plan.rows[k + 1].ay;
      return before * after > 0.0 ? std::min(std::abs(before), std::abs(after)) : 0.0;
    };
    for (std::size_t k : {std::size_t{1}, std::size_t{2}, std::size_t{3}, n - 5, n - 4, n - 3})
      EXPECT_LT(spike(k), 0.2) << to_string(objective) << " segment " << k;
    if (objective == Objective::ms) {  // the paper's MS on the same road snaps at both ends: 5.49 and -3.43 m/s^2
      PlannerOptions paper = options_for(objective, 3.0);
      paper.kinematics = KinematicsModel::paper;
      const Plan polyline = plan_integral(route, paper, IpoptSolver{});
      EXPECT_GT(polyline.rows.front().ay - first.ay, 2.0);
      EXPECT_LT(polyline.rows[n - 2].ay - last.ay, -1.5);
    }
  }
}
