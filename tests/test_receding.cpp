// The receding-horizon planner: consistency with the integral planner,
// continuity across steps, fallbacks under injected failures, bad input.
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/core/input_error.hpp"
#include "internal/receding_hooks.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "reference.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace calmride;
using namespace calmride::planner;

namespace {
PlannerOptions options_for(Objective objective, double weight = 2.0) { return test::options_for(objective, weight); }
RecedingOptions rh_for(double tp, int np) {
  RecedingOptions rh;
  rh.preview_time = tp;
  rh.horizon = np;
  return rh;
}
}  // namespace

TEST(Receding, AHorizonCoveringTheRouteReproducesTheIntegralSolution) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const IpoptSolver solver;
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const PlannerOptions options = options_for(objective);
    PlanningProblem integral(integral_setup(route, options));
    const SolveResult ref = solver.solve(integral, integral.initial_guess(), SolverOptions{});
    ASSERT_TRUE(ref.converged());
    // Np = N - 1 intervals and a preview just longer than the route: the
    // horizon shrinks onto exactly the integral stations.
    const int intervals = integral.stations() - 1;
    const double spacing = route.length() / intervals;
    RecedingOptions rh = rh_for(spacing * intervals / route.scenario().initial_speed * (1.0 + 1e-9), intervals);
    const HorizonStart start = route_start(route, options.kinematics);
    const std::vector<double> s = horizon_stations(route, start, rh);
    ASSERT_EQ(s.size(), static_cast<std::size_t>(integral.stations()));
    for (std::size_t k = 0; k < s.size(); ++k) EXPECT_NEAR(s[k], route.stations()[k].s, 1e-9);
    PlanningProblem step(horizon_setup(route, start, options, rh));
    const SolveResult one = solver.solve(step, step.initial_guess(), SolverOptions{});
    ASSERT_TRUE(one.converged());
    EXPECT_NEAR(one.objective, ref.objective, 1e-7 * ref.objective) << to_string(objective);
    for (int k = 0; k < integral.stations(); ++k) {
      EXPECT_NEAR(one.x(step.y_index(k)), ref.x(integral.y_index(k)), 1e-4);
      EXPECT_NEAR(one.x(step.v_index(k)), ref.x(integral.v_index(k)), 1e-4);
    }
  }
}

TEST(Receding, ExecutedStepsAreContinuousInOffsetSpeedAndFilterState) {
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  RecedingOptions rh = rh_for(3.0, 15);
  std::vector<internal::StepRecord> records;
  internal::RecedingHooks hooks;
  hooks.on_step = [&](const internal::StepRecord& r) { records.push_back(r); };
  const Plan plan = internal::plan_receding(route, options_for(Objective::ms), rh, IpoptSolver{}, hooks);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(plan.receding->steps));
  ASSERT_EQ(plan.rows.size(), records.size() + 1);
  for (std::size_t i = 0; i + 1 < records.size(); ++i) {
    const internal::StepRecord& now = records[i];
    const internal::StepRecord& next = records[i + 1];
    ASSERT_FALSE(now.fallback);
    // The next step starts exactly where this one's first step ends ...
    EXPECT_EQ(next.start.s, now.stations[1]);
    EXPECT_EQ(next.start.offset, now.offsets[1]);
    EXPECT_EQ(next.start.speed, now.speeds[1]);
    // ... its previous waypoint is this step's current one ...
    const scenarios::CentrePoint c = route.at(now.start.s);
    EXPECT_NEAR((next.start.previous_point - (c.position() + now.start.offset * c.left_normal())).norm(), 0.0, 1e-12);
    // ... and the carried filter history equals the states this step planned there.
    EXPECT_NEAR((next.start.states.longitudinal - now.predicted_next.longitudinal).norm(), 0.0, 1e-5);
    EXPECT_NEAR((next.start.states.lateral - now.predicted_next.lateral).norm(), 0.0, 1e-5);
    // The executed rows are those waypoints.
    EXPECT_EQ(plan.rows[i + 1].offset, now.offsets[1]);
    EXPECT_EQ(plan.rows[i + 1].v, now.speeds[1]);
  }
  // Stations advance by v Tp / Np and the run ends at the route end at the final speed.
  for (std::size_t i = 1; i < plan.rows.size(); ++i) EXPECT_GT(plan.rows[i].s, plan.rows[i - 1].s);
  EXPECT_EQ(plan.rows.back().s, route.length());
  EXPECT_NEAR(plan.rows.back().v, *route.scenario().final_speed, 1e-9);
  EXPECT_EQ(to_string(plan.mode), std::string("rh"));
}

TEST(Receding, HorizonShrinksToTheRouteEnd) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const RecedingOptions rh = rh_for(4.0, 20);
  HorizonStart start = route_start(route, KinematicsModel::continuous);
  start.s = route.length() - 10.0;
  start.speed = 10.0;  // nominal spacing 2 m, preview 40 m > 10 m left
  const std::vector<double> s = horizon_stations(route, start, rh);
  ASSERT_EQ(s.size(), 6u);
  EXPECT_EQ(s.back(), route.length());
  const ProblemSetup setup = horizon_setup(route, start, options_for(Objective::ma), rh);
  EXPECT_EQ(setup.v_lo.back(), *route.scenario().final_speed);
  EXPECT_EQ(setup.v_hi.back(), *route.scenario().final_speed);
  start.s = 10.0;  // far from the end: full horizon, final speed free
  const ProblemSetup far = horizon_setup(route, start, options_for(Objective::ma), rh);
  EXPECT_EQ(far.centres.size(), 21u);
  EXPECT_LT(far.v_lo.back(), far.v_hi.back());
}

TEST(Receding, InjectedFailuresFallBackAndAreReported) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const RecedingOptions rh = rh_for(3.0, 15);
  internal::RecedingHooks hooks;
  hooks.inject_failures = {3, 4, 10};
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const Plan plan = internal::plan_receding(route, options_for(objective), rh, IpoptSolver{}, hooks);
    ASSERT_TRUE(plan.receding.has_value());
    EXPECT_EQ(plan.receding->fallbacks, 3);
    EXPECT_EQ(plan.receding->fallback_steps, (std::vector<int>{3, 4, 10}));
    EXPECT_EQ(plan.rows.back().s, route.length());
    EXPECT_EQ(plan.solver.status, "Completed_With_Fallbacks");
    const Plan clean = plan_receding(route, options_for(objective), rh_for(3.0, 15), IpoptSolver{});
    EXPECT_EQ(clean.receding->fallbacks, 0);
    EXPECT_NEAR(plan.travel_time(), clean.travel_time(), 0.5);  // the fallback follows the earlier plan
  }
}

TEST(Receding, FailureWithNoEarlierPlanStopsWithAClearError) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  internal::RecedingHooks hooks;
  hooks.inject_failures = {0};
  try {
    internal::plan_receding(route, options_for(Objective::ma), rh_for(3.0, 15), IpoptSolver{}, hooks);
    FAIL();
  } catch (const PlanningError& e) {
    EXPECT_NE(std::string(e.what()).find("no earlier plan"), std::string::npos) << e.what();
  }
}

TEST(Receding, WarmStartsSaveIterationsAndReachTheSamePlan) {
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  RecedingOptions warm = rh_for(4.0, 20), cold = rh_for(4.0, 20);
  cold.warm_start = false;
  const Plan a = plan_receding(route, options_for(Objective::ms), warm, IpoptSolver{});
  const Plan b = plan_receding(route, options_for(Objective::ms), cold, IpoptSolver{});
  EXPECT_LT(a.receding->iterations_total, b.receding->iterations_total);
  EXPECT_NEAR(a.metrics.d_ms, b.metrics.d_ms, 1e-3 * b.metrics.d_ms);
  EXPECT_NEAR(a.travel_time(), b.travel_time(), 1e-3);
}

TEST(Receding, TargetTimeSearchOverWholeRuns) {
  const scenarios::Route route(scenarios::load_scenario("urban-corner"));
  const IpoptSolver solver;
  const RecedingOptions rh = rh_for(3.0, 15);
  const Plan fast = plan_receding(route, options_for(Objective::ma, 20.0), rh, solver);
  const Plan slow = plan_receding(route, options_for(Objective::ma, 0.5), rh, solver);
  const double target = 0.5 * (fast.travel_time() + slow.travel_time());
  const Plan plan = plan_receding_for_target_time(route, options_for(Objective::ma), rh, target, solver);
  EXPECT_NEAR(plan.travel_time(), target, 0.1);
  EXPECT_TRUE(plan.solver.success);
}

TEST(Receding, BadPreviewParametersAreInputErrors) {
  auto field_of = [](double tp, double ts) {
    try {
      receding_options_from(tp, ts);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field_of(0.0, 0.2), "tp");
  EXPECT_EQ(field_of(-3.0, 0.2), "tp");
  EXPECT_EQ(field_of(3.0, 0.0), "ts");
  EXPECT_EQ(field_of(3.0, 0.7), "ts");  // Tp / Ts not whole
  EXPECT_EQ(field_of(0.5, 0.5), "ts");  // Np = 1
  EXPECT_EQ(field_of(5.0, 0.1), "accepted");
  // Step counts are bounded before any conversion to int (an endless run and Np = -2^31 before).
  EXPECT_EQ(field_of(5e-6, 1e-6), "ts");
  EXPECT_EQ(field_of(1e10, 1.0), "tp");
  EXPECT_EQ(receding_options_from(5.0, 0.1).horizon, 50);
  EXPECT_EQ(receding_options_from(3.0, 0.5).horizon, 6);
  RecedingOptions rh;
  rh.horizon = 1;
  EXPECT_THROW(validate(rh, "x"), InputError);
}

TEST(Receding, RunsAreDeterministic) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const Plan a = plan_receding(route, options_for(Objective::ms), rh_for(3.0, 15), IpoptSolver{});
  const Plan b = plan_receding(route, options_for(Objective::ms), rh_for(3.0, 15), IpoptSolver{});
  EXPECT_EQ(output::plan_table(a).text(), output::plan_table(b).text());
}

// The plan ends as the end conditions say, in both modes: by default on the lane
// centre with the last segment along the lane; with a free offset, still aligned.
TEST(EndConditions, PlansEndOnTheLaneCentreAlongTheLaneInBothModes) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));  // ends on a straight
  const double lane_heading = route.at(route.length()).heading;
  for (Objective objective : {Objective::ms, Objective::ma}) {
    PlannerOptions o = options_for(objective, 2.0);
    for (bool fix : {true, false}) {
      o.end.fix_offset = fix;
      o.end.offset = 0.0;
      const Plan integral = plan_integral(route, o, IpoptSolver{});
      const Plan rh = plan_receding(route, o, rh_for(3.0, 15), IpoptSolver{});
      for (const Plan* plan : {&integral, &rh}) {
        ASSERT_TRUE(plan->solver.success) << to_string(plan->mode);
        const auto& rows = plan->rows;
        const std::size_t n = rows.size();
        EXPECT_NEAR(rows[n - 2].offset, rows[n - 1].offset, 1e-6) << to_string(plan->mode) << " fix " << fix;
        if (fix) {
          EXPECT_NEAR(rows[n - 1].offset, 0.0, 1e-9) << to_string(plan->mode);
        }
        const double segment_heading = std::atan2(rows[n - 1].y - rows[n - 2].y, rows[n - 1].x - rows[n - 2].x);
        EXPECT_NEAR(std::remainder(segment_heading - lane_heading, 2.0 * M_PI), 0.0, 1e-6)
            << to_string(plan->mode) << " fix " << fix;
      }
    }
  }
}

// The controllers' smooth path through a real plan's waypoints keeps to the
// lateral bounds the planner respected, as closely as the plan's own polyline
// does between its stations (a12-exit, MS, the 69 s weight).
TEST(SmoothReference, StaysWithinThePlannersLateralBounds) {
  const scenarios::Route route(scenarios::load_scenario("a12-exit"));
  const Plan plan = plan_integral(route, options_for(Objective::ms, 8.463), IpoptSolver{});
  ASSERT_TRUE(plan.solver.success);
  const scenarios::Polyline centre = scenarios::centre_line(route);
  // Smallest margin y_max - |offset| along a path, offsets from the exact centre line
  // (the centre polyline's nearest point, refined by Newton on s).
  auto worst_margin = [&](const scenarios::Polyline& path) {
    double worst = 1e9;
    for (double s = 0.0; s < path.length(); s += 0.1) {
      const Eigen::Vector2d p = path.point_at(s);
      double along = centre.errors(p, 0.0).along, lateral = 0.0;
      for (int i = 0; i < 4; ++i) {
        const scenarios::CentrePoint c = route.at(along);
        lateral = (p - c.position()).dot(c.left_normal());
        along += (p - c.position()).dot(c.tangent()) / (1.0 - c.curvature * lateral);
      }
      worst = std::min(worst, route.y_max_at(along) - std::abs(lateral));
    }
    return worst;
  };
  std::vector<Eigen::Vector2d> waypoints;
  for (const PlanRow& r : plan.rows) waypoints.emplace_back(r.x, r.y);
  const double polyline = worst_margin(scenarios::Polyline(waypoints));
  const double smooth = worst_margin(tracking::internal::Reference(plan).path());
  // Measured: polyline -0.037 m (chords of the inner bound on curves and tapers), smooth path -0.029 m.
  EXPECT_GT(smooth, polyline - 0.005) << "polyline " << polyline << " m, smooth " << smooth << " m";
  EXPECT_GT(smooth, -0.05);  // the lateral bounds keep 0.2 m from the lane edge
}

// A plan on the route's stations: an integral plan comes back as it was; a
// receding-horizon plan there is a feasible point of the integral problem, so
// its D + W T is no lower than the integral optimum at the same W.
TEST(Receding, PlansOnTheRouteStationsCompareWithTheIntegralOptimum) {
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  for (Objective objective : {Objective::ms, Objective::ma}) {
    const PlannerOptions options = options_for(objective);
    const Plan integral = plan_integral(route, options, IpoptSolver{});
    const Plan same = on_route_stations(integral, route, options.comfort);
    ASSERT_EQ(same.rows.size(), integral.rows.size());
    EXPECT_NEAR(same.metrics.d_ms, integral.metrics.d_ms, 1e-9 * integral.metrics.d_ms);
    EXPECT_NEAR(same.metrics.d_ma, integral.metrics.d_ma, 1e-9 * integral.metrics.d_ma);
    EXPECT_NEAR(same.travel_time(), integral.travel_time(), 1e-9);
    const Plan rh = plan_receding(route, options, rh_for(3.0, 6), IpoptSolver{});  // Ts 0.5 s: rows far apart
    ASSERT_LT(rh.rows.size(), integral.rows.size());
    const Plan on = on_route_stations(rh, route, options.comfort);
    ASSERT_EQ(on.rows.size(), route.stations().size());
    EXPECT_NEAR(on.travel_time(), rh.travel_time(), 0.01 * rh.travel_time());
    auto j = [&](const Plan& p) {
      return (objective == Objective::ms ? p.metrics.d_ms : p.metrics.d_ma) + options.weight * p.travel_time();
    };
    EXPECT_GE(j(on), j(integral) * (1.0 - 1e-6)) << to_string(objective);
  }
}
