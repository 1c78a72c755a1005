#include "calmride/planner/integral.hpp"
#include "calmride/core/text.hpp"

#include "calmride/planner/kinematics.hpp"
#include "internal/segment.hpp"
#include "internal/stations.hpp"
#include "calmride/planner/weight_search.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include "calmride/core/cubic_spline.hpp"

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <limits>

namespace calmride::planner {

ProblemSetup internal::station_setup(const scenarios::Route& route, const std::vector<double>& stations,
                                     const PlannerOptions& options) {
  ProblemSetup setup;
  for (double s : stations) {
    const scenarios::CentrePoint c = route.at(s);
    setup.centres.push_back(c.position());
    setup.normals.push_back(c.left_normal());
    setup.centre_curvature.push_back(c.curvature);
    setup.y_lo.push_back(route.y_min_at(s));
    setup.y_hi.push_back(route.y_max_at(s));
    setup.v_lo.push_back(route.v_min_at(s));
    setup.v_hi.push_back(route.v_max_at(s));
  }
  setup.objective = options.objective;
  setup.kinematics = options.kinematics;
  setup.weight = options.weight;
  setup.comfort = options.comfort;
  setup.constraints = options.constraints;
  setup.jerk_weight = jerk_weight_of(options);
  return setup;
}

void check_end_conditions(const EndConditions& end, const scenarios::Route& route, const std::string& source) {
  const double y_max = route.y_max_at(route.length());
  if (end.fix_offset && std::abs(end.offset) > y_max)
    throw InputError(source, "end.offset", number_text(end.offset),
                     "outside the lateral bounds +-" + number_text(y_max) + " m at the route end");
}

void internal::apply_end_conditions(ProblemSetup& setup, const EndConditions& end, const scenarios::Route& route) {
  const std::size_t n = setup.y_lo.size();
  const bool align = end.align_heading && n >= 3;
  if (end.fix_offset) {
    check_end_conditions(end, route, route.scenario().source);
    setup.y_lo[n - 1] = setup.y_hi[n - 1] = end.offset;
    if (align) setup.y_lo[n - 2] = setup.y_hi[n - 2] = std::clamp(end.offset, setup.y_lo[n - 2], setup.y_hi[n - 2]);
    if (align && setup.kinematics == KinematicsModel::continuous && n >= 4)
      setup.y_lo[n - 3] = setup.y_hi[n - 3] = std::clamp(end.offset, setup.y_lo[n - 3], setup.y_hi[n - 3]);
  } else if (align) {
    setup.equal_last_offsets = true;
  } else if (end.align_heading && setup.y_lo[0] == setup.y_hi[0]) {  // two stations, y_0 fixed: tie y_1 to it
    setup.y_lo[1] = setup.y_hi[1] = setup.y_lo[0];
  }
}

void internal::pin_start_curvature(ProblemSetup& setup, double curvature) {
  if (setup.kinematics != KinematicsModel::continuous || setup.y_lo[1] == setup.y_hi[1]) return;
  const Eigen::Vector2d p0 = setup.centres[0] + setup.y_lo[0] * setup.normals[0];
  const auto kappa = [&](double y) {  // the station-0 curvature with y_1 = y; rises with y
    const Eigen::Vector2d p1 = setup.centres[1] + y * setup.normals[1];
    return station_curvature(setup.previous_point.data(), p0.data(), p1.data());
  };
  double lo = setup.y_lo[1], hi = setup.y_hi[1];
  if (kappa(lo) > curvature || kappa(hi) < curvature) return;  // the circle leaves the road: left free
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {           // bisection: monotone, deterministic
    const double mid = 0.5 * (lo + hi);
    (kappa(mid) < curvature ? lo : hi) = mid;
  }
  setup.y_lo[1] = setup.y_hi[1] = 0.5 * (lo + hi);
}

ProblemSetup integral_setup(const scenarios::Route& route, const PlannerOptions& options) {
  validate(options, route.scenario().source);
  const scenarios::Scenario& sc = route.scenario();
  std::vector<double> stations;
  for (const scenarios::Station& st : route.stations()) stations.push_back(st.s);
  ProblemSetup setup = internal::station_setup(route, stations, options);
  setup.y_lo.front() = setup.y_hi.front() = sc.initial_offset;
  setup.v_lo.front() = setup.v_hi.front() = sc.initial_speed;
  if (sc.final_speed) setup.v_lo.back() = setup.v_hi.back() = *sc.final_speed;
  internal::apply_end_conditions(setup, options.end, route);
  setup.previous_point = initial_previous_point(route, options.kinematics);
  internal::pin_start_curvature(setup, route_start_curvature(route));
  return setup;
}

Eigen::Vector2d initial_previous_point(const scenarios::Route& route, KinematicsModel model) {
  const scenarios::Scenario& sc = route.scenario();
  const scenarios::CentrePoint start = route.at(0.0);
  const double d = sc.station_spacing, y = sc.initial_offset;
  if (model == KinematicsModel::paper) return start.position() - d * start.tangent() + y * start.left_normal();
  // Arc length -d on the circle of the centre line's start curvature k, and its normal there:
  // c0 - sin(k d)/k t + (1 - cos(k d))/k n, normal sin(k d) t + cos(k d) n (straight as k -> 0).
  const double k = start.curvature, a = k * d;
  const double back = std::abs(a) < 1e-8 ? d : std::sin(a) / k,
               side = std::abs(a) < 1e-8 ? 0.5 * k * d * d : (1.0 - std::cos(a)) / k;
  const Eigen::Vector2d t = start.tangent(), n = start.left_normal();
  return start.position() - back * t + side * n + y * (std::sin(a) * t + std::cos(a) * n);
}

double route_start_curvature(const scenarios::Route& route) {
  const double k = route.at(0.0).curvature, y = route.scenario().initial_offset;
  return k / (1.0 - y * k);
}

namespace {

// Rows from waypoints; with `comfort` also the metrics and weighted accelerations.
Plan rows_of(const scenarios::Route& route, const std::vector<double>& s, const std::vector<double>& offsets,
             const std::vector<double>& speeds, const Eigen::Vector2d& previous_point, const ComfortSettings* comfort,
             KinematicsModel model) {
  const std::size_t n = s.size();
  std::vector<Eigen::Vector2d> points(n);
  for (std::size_t k = 0; k < n; ++k) {
    const scenarios::CentrePoint c = route.at(s[k]);
    points[k] = c.position() + offsets[k] * c.left_normal();
  }
  const Kinematics kin = compute_kinematics(points, speeds, previous_point, model);
  const bool continuous = model == KinematicsModel::continuous;
  Plan plan;
  plan.scenario = route.scenario().name;
  plan.kinematics = model;
  if (comfort) plan.metrics = evaluate_comfort(kin.series(), *comfort);
  for (std::size_t k = 0; k < n; ++k) {
    PlanRow r;
    r.k = static_cast<int>(k);
    r.s = s[k];
    r.t = kin.time[k];
    r.x = points[k].x();
    r.y = points[k].y();
    r.heading = kin.station_heading[k];
    r.offset = offsets[k];
    r.v = speeds[k];
    if (k + 1 < n) {
      r.ax = kin.ax[k];
      r.ay = kin.ay[k];
      if (comfort) r.ax_w = plan.metrics.ax_w[k], r.ay_w = plan.metrics.ay_w[k];
      r.curvature = kin.curvature[k];
      r.dt = kin.dt[k];
    }
    if (continuous) r.curvature = kin.station_curvature[k];  // the path's at every station, the last included
    plan.rows.push_back(r);
  }
  return plan;
}

}  // namespace

Plan assemble_plan(const scenarios::Route& route, Objective objective, double weight, const ComfortSettings& comfort,
                   const std::vector<double>& s, const std::vector<double>& offsets, const std::vector<double>& speeds,
                   const Eigen::Vector2d& previous_point, KinematicsModel model) {
  Plan plan = rows_of(route, s, offsets, speeds, previous_point, &comfort, model);
  plan.objective = objective;
  plan.weight = weight;
  return plan;
}

Plan plan_rows(const scenarios::Route& route, const std::vector<double>& s, const std::vector<double>& offsets,
               const std::vector<double>& speeds, const Eigen::Vector2d& previous_point) {
  return rows_of(route, s, offsets, speeds, previous_point, nullptr, KinematicsModel::paper);
}

namespace {

// The Plan for a decision vector of `problem` on the route's stations.
Plan make_plan(const scenarios::Route& route, const PlanningProblem& problem, const Eigen::VectorXd& x) {
  std::vector<double> s, offsets;
  for (int k = 0; k < problem.stations(); ++k) {
    s.push_back(route.stations()[static_cast<std::size_t>(k)].s);
    offsets.push_back(x(problem.y_index(k)));
  }
  const ProblemSetup& setup = problem.setup();
  Plan plan = assemble_plan(route, setup.objective, setup.weight, setup.comfort, s, offsets, problem.speeds(x),
                            setup.previous_point, setup.kinematics);
  plan.jerk_weight = setup.jerk_weight;
  return plan;
}

struct Attempt {
  double log_weight = 0.0;
  double travel_time = 0.0;
  SolveResult result;
};

Attempt solve_at(PlanningProblem& problem, double log_weight, const Eigen::VectorXd& x0, const PlannerOptions& options,
                 const NlpSolver& solver) {
  problem.set_weight(std::exp(log_weight));
  Attempt a;
  a.log_weight = log_weight;
  a.result = solver.solve(problem, x0, options.solver);
  const std::vector<double> dt = compute_kinematics(problem.waypoints(a.result.x), problem.speeds(a.result.x),
                                                    problem.setup().previous_point, problem.setup().kinematics)
                                     .dt;
  for (double d : dt) a.travel_time += d;
  return a;
}

Plan finish(const scenarios::Route& route, PlanningProblem& problem, const Attempt& a, int solves, double total_time) {
  problem.set_weight(std::exp(a.log_weight));
  Plan plan = make_plan(route, problem, a.result.x);
  plan.solver = {a.result.usable(), a.result.details.status, a.result.message, a.result.iterations,
                 total_time,        a.result.objective,      solves,           a.result.details.solver};
  return plan;
}

}  // namespace

Plan on_route_stations(const Plan& plan, const scenarios::Route& route, const ComfortSettings& comfort) {
  const std::size_t n = plan.rows.size();
  if (n < 2) throw std::invalid_argument("on_route_stations: a plan needs at least two rows");
  // Offset: a clamped cubic spline in s through the rows, end slopes those of the
  // first and last segments (a polyline would put kinks, and lateral
  // acceleration spikes, at every row). Speed: v^2 linear in s, exact for the
  // constant acceleration each segment of a plan has.
  std::vector<double> knots, offsets_at;
  for (const PlanRow& r : plan.rows) knots.push_back(r.s), offsets_at.push_back(r.offset);
  const double d0 = (offsets_at[1] - offsets_at[0]) / (knots[1] - knots[0]);
  const double dn = (offsets_at[n - 1] - offsets_at[n - 2]) / (knots[n - 1] - knots[n - 2]);
  const core::CubicSpline offset(knots, offsets_at, d0, dn);
  std::vector<double> s, offsets, speeds;
  std::size_t i = 1;
  for (const scenarios::Station& st : route.stations()) {
    while (i + 1 < n && plan.rows[i].s < st.s) ++i;
    const PlanRow &a = plan.rows[i - 1], &b = plan.rows[i];
    const double u = std::clamp((st.s - a.s) / std::max(1e-12, b.s - a.s), 0.0, 1.0);
    s.push_back(st.s), offsets.push_back(offset(st.s)),
        speeds.push_back(std::sqrt(a.v * a.v + u * (b.v * b.v - a.v * a.v)));
  }
  Plan out = assemble_plan(route, plan.objective, plan.weight, comfort, s, offsets, speeds,
                           initial_previous_point(route, plan.kinematics), plan.kinematics);
  out.scenario_source = plan.scenario_source, out.mode = plan.mode, out.target_time = plan.target_time;
  return out;
}

Plan plan_integral(const scenarios::Route& route, const PlannerOptions& options, const NlpSolver& solver) {
  PlanningProblem problem(integral_setup(route, options));
  const Attempt a = solve_at(problem, std::log(options.weight), problem.initial_guess(), options, solver);
  return finish(route, problem, a, 1, a.result.solve_time_s);
}

Plan plan_for_target_time(const scenarios::Route& route, const PlannerOptions& options, double target,
                          const NlpSolver& solver, const std::function<void(const std::string&)>& progress,
                          const std::string& source) {
  PlanningProblem problem(integral_setup(route, options));
  int solves = 0;
  double total_time = 0.0;
  const std::function<Attempt(double, const Attempt*)> solve = [&](double log_w, const Attempt* nearest) {
    Attempt a = solve_at(problem, log_w, nearest ? nearest->result.x : problem.initial_guess(), options, solver);
    ++solves;
    total_time += a.result.solve_time_s;
    if (progress)
      progress("solve " + std::to_string(solves) + ": W = " + core::fixed(std::exp(log_w), 4) + ", T = " +
               core::fixed(a.travel_time, 2) + " s (target " + number_text(target) + " s), " + a.result.details.status);
    return a;
  };
  bool converged = true;
  const Attempt best =
      search_weight<Attempt>(target, options.target_time_tolerance, options.weight, solve, converged, source);
  Plan plan = finish(route, problem, best, solves, total_time);
  plan.target_time = target;
  if (!converged) {
    plan.solver.success = false;
    plan.solver.message =
        "target-time search did not reach the tolerance; closest travel time " + number_text(best.travel_time) + " s";
  }
  return plan;
}

}  // namespace calmride::planner
