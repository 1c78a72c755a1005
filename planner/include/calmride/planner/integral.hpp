#pragma once
// The integral planner: one NLP over every station of the route, and the
// search for the weight W whose optimal plan has a given travel time.
#include "calmride/planner/nlp.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/planner/plan.hpp"
#include "calmride/planner/problem.hpp"
#include "calmride/scenarios/route.hpp"

#include <functional>
#include <string>

namespace calmride::planner {

// Bounds and geometry from the route: y_0 fixed at the scenario's initial
// offset, v_0 at the initial speed, v_N at the final speed when given; the
// waypoint before station 0 lies d_nom behind it along the start heading.
ProblemSetup integral_setup(const scenarios::Route& route, const PlannerOptions& options);

// A fixed end offset must lie within the lateral bounds at the route end;
// InputError naming `source` (where the end conditions came from) otherwise.
void check_end_conditions(const EndConditions& end, const scenarios::Route& route, const std::string& source);

// The waypoint before the route's first, d_nom behind it at the initial offset:
// along the start heading (paper), or on the lane's osculating circle at the
// start (continuous), so that the first station's curvature is the lane's.
Eigen::Vector2d initial_previous_point(const scenarios::Route& route, KinematicsModel model);
// The curvature of the car's path at the route start, 1/m: the lane's, at the
// initial offset (the parallel curve, k / (1 - y k)); a car enters following its lane.
double route_start_curvature(const scenarios::Route& route);

// A Plan from waypoints at stations `s` (with offsets and speeds), however they
// were planned; kinematics and comfort metrics (tail included) are evaluated on them.
// `model`: paper for waypoints that claim no more than a polyline (files, other planners).
Plan assemble_plan(const scenarios::Route& route, Objective objective, double weight, const ComfortSettings& comfort,
                   const std::vector<double>& s, const std::vector<double>& offsets, const std::vector<double>& speeds,
                   const Eigen::Vector2d& previous_point, KinematicsModel model = KinematicsModel::paper);
// The same rows without the comfort metrics (and weighted accelerations), for
// plans only followed, not scored (an external planner's answers).
Plan plan_rows(const scenarios::Route& route, const std::vector<double>& s, const std::vector<double>& offsets,
               const std::vector<double>& speeds, const Eigen::Vector2d& previous_point);

// The plan put onto the route's stations (offset by a cubic spline in s through
// its rows, speed with v^2 linear in s): the same motion on the integral problem's
// discretisation, so that its D and T compare with the integral planner's (a
// receding-horizon plan's rows are one step Ts apart, and D depends on the
// segments it is evaluated on). An integral plan comes back unchanged.
Plan on_route_stations(const Plan& plan, const scenarios::Route& route, const ComfortSettings& comfort);

// One solve at options.weight. The plan's solver report says whether it converged.
Plan plan_integral(const scenarios::Route& route, const PlannerOptions& options, const NlpSolver& solver);

// Finds W with |T(W) - target| <= options.target_time_tolerance by bracketing and
// regula falsi on log W, each solve warm-started from the nearest earlier one.
// Throws InputError if the target lies outside the travel times reachable for
// W in [1e-6, 1e6].
// `progress` (optional) receives one line per solve.
Plan plan_for_target_time(const scenarios::Route& route, const PlannerOptions& options, double target_time,
                          const NlpSolver& solver, const std::function<void(const std::string&)>& progress = {},
                          const std::string& source = "plan request");

}  // namespace calmride::planner
