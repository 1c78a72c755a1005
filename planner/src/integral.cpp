#include "calmride/planner/integral.hpp"

#include "calmride/planner/kinematics.hpp"
#include "calmride/scenarios/input_error.hpp"
#include "calmride/scenarios/json_fields.hpp"

#include <cmath>
#include <limits>

namespace calmride::planner {

ProblemSetup integral_setup(const scenarios::Route& route, const PlannerOptions& options) {
  validate(options, route.scenario().source);
  const scenarios::Scenario& sc = route.scenario();
  ProblemSetup setup;
  for (const scenarios::Station& st : route.stations()) {
    setup.centres.push_back(st.centre.position());
    setup.normals.push_back(st.centre.left_normal());
    setup.centre_curvature.push_back(st.centre.curvature);
    setup.y_lo.push_back(st.y_min);
    setup.y_hi.push_back(st.y_max);
    setup.v_lo.push_back(st.v_min);
    setup.v_hi.push_back(st.v_max);
  }
  setup.y_lo.front() = setup.y_hi.front() = sc.initial_offset;
  setup.v_lo.front() = setup.v_hi.front() = sc.initial_speed;
  if (sc.final_speed) setup.v_lo.back() = setup.v_hi.back() = *sc.final_speed;
  const scenarios::CentrePoint start = route.at(0.0);
  setup.previous_point = start.position() - sc.station_spacing * start.tangent() + sc.initial_offset * start.left_normal();
  setup.objective = options.objective;
  setup.weight = options.weight;
  setup.comfort = options.comfort;
  return setup;
}

Plan make_plan(const scenarios::Route& route, const PlanningProblem& problem, const Eigen::VectorXd& x) {
  const std::vector<Eigen::Vector2d> points = problem.waypoints(x);
  const std::vector<double> speeds = problem.speeds(x);
  const Kinematics kin = compute_kinematics(points, speeds, problem.setup().previous_point);
  Plan plan;
  plan.scenario = route.scenario().name;
  plan.objective = problem.setup().objective;
  plan.weight = problem.setup().weight;
  plan.metrics = evaluate_comfort(kin.series(), problem.setup().comfort, problem.setup().initial_states);
  const std::size_t n = points.size();
  for (std::size_t k = 0; k < n; ++k) {
    PlanRow r;
    r.k = static_cast<int>(k);
    r.s = route.stations()[k].s;
    r.t = kin.time[k];
    r.x = points[k].x();
    r.y = points[k].y();
    r.heading = kin.heading[std::min(k, n - 2)];
    r.offset = x(problem.y_index(static_cast<int>(k)));
    r.v = speeds[k];
    if (k + 1 < n) {
      r.ax = kin.ax[k];
      r.ay = kin.ay[k];
      r.ax_w = plan.metrics.ax_w[k];
      r.ay_w = plan.metrics.ay_w[k];
      r.curvature = kin.curvature[k];
      r.dt = kin.dt[k];
    }
    plan.rows.push_back(r);
  }
  return plan;
}

namespace {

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
                                                    problem.setup().previous_point).dt;
  for (double d : dt) a.travel_time += d;
  return a;
}

Plan finish(const scenarios::Route& route, PlanningProblem& problem, const Attempt& a, int solves, double total_time) {
  problem.set_weight(std::exp(a.log_weight));
  Plan plan = make_plan(route, problem, a.result.x);
  plan.solver = {a.result.success, a.result.status, a.result.message, a.result.iterations, total_time, a.result.objective, solves};
  return plan;
}

}  // namespace

Plan plan_integral(const scenarios::Route& route, const PlannerOptions& options, const NlpSolver& solver) {
  PlanningProblem problem(integral_setup(route, options));
  const Attempt a = solve_at(problem, std::log(options.weight), problem.initial_guess(), options, solver);
  return finish(route, problem, a, 1, a.result.solve_time_s);
}

Plan plan_for_target_time(const scenarios::Route& route, const PlannerOptions& options, double target,
                          const NlpSolver& solver, const std::function<void(const std::string&)>& progress) {
  if (!(target > 0.0) || !std::isfinite(target))
    throw InputError("command line", "--target-time", number_text(target), "must be a positive number of seconds");
  PlanningProblem problem(integral_setup(route, options));
  const double log_min = std::log(1e-6), log_max = std::log(1e6), step = std::log(4.0);
  const double tol = options.target_time_tolerance;
  int solves = 0;
  double total_time = 0.0;
  auto run = [&](double log_w, const Eigen::VectorXd& x0) {
    Attempt a = solve_at(problem, log_w, x0, options, solver);
    ++solves;
    total_time += a.result.solve_time_s;
    if (progress)
      progress("solve " + std::to_string(solves) + ": W = " + number_text(std::exp(log_w)) + ", T = " +
               number_text(a.travel_time) + " s (target " + number_text(target) + " s), " + a.result.status);
    return a;
  };
  auto done = [&](const Attempt& a) {
    Plan plan = finish(route, problem, a, solves, total_time);
    plan.target_time = target;
    return plan;
  };

  // T(W) falls as W grows. Bracket the target: slow (T > target) and fast (T < target).
  Attempt first = run(std::log(options.weight), problem.initial_guess());
  if (std::abs(first.travel_time - target) <= tol) return done(first);
  Attempt slow = first, fast = first;
  const bool too_slow = first.travel_time > target;
  Attempt& moving = too_slow ? fast : slow;
  while ((moving.travel_time > target) == too_slow) {
    const double next = moving.log_weight + (too_slow ? step : -step);
    if (next < log_min || next > log_max)
      throw InputError("command line", "--target-time", number_text(target),
                       "is not reachable: travel time reaches " + number_text(moving.travel_time) +
                           " s at W = " + number_text(std::exp(moving.log_weight)));
    (too_slow ? slow : fast) = moving;
    moving = run(next, moving.result.x);
    if (std::abs(moving.travel_time - target) <= tol) return done(moving);
  }

  // Regula falsi (Illinois variant) on f(log W) = T - target.
  double f_slow = slow.travel_time - target, f_fast = fast.travel_time - target;
  int side = 0;
  for (int iteration = 0; iteration < 40; ++iteration) {
    double log_w = (slow.log_weight * f_fast - fast.log_weight * f_slow) / (f_fast - f_slow);
    if (!std::isfinite(log_w)) log_w = 0.5 * (slow.log_weight + fast.log_weight);
    const Eigen::VectorXd& x0 = std::abs(f_slow) < std::abs(f_fast) ? slow.result.x : fast.result.x;
    Attempt a = run(log_w, x0);
    const double f = a.travel_time - target;
    if (std::abs(f) <= tol) return done(a);
    if (f > 0.0) {
      slow = a, f_slow = f;
      if (side == +1) f_fast /= 2.0;
      side = +1;
    } else {
      fast = a, f_fast = f;
      if (side == -1) f_slow /= 2.0;
      side = -1;
    }
  }
  Attempt best = std::abs(slow.travel_time - target) < std::abs(fast.travel_time - target) ? slow : fast;
  Plan plan = done(best);
  plan.solver.success = false;
  plan.solver.message = "target-time search did not reach the tolerance; closest travel time " +
                        number_text(best.travel_time) + " s";
  return plan;
}

}  // namespace calmride::planner
