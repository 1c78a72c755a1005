#include "calmride/planner/receding.hpp"

#include "calmride/planner/kinematics.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "internal/segment.hpp"
#include "internal/weight_search.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::planner {
namespace {

struct Waypoint {
  double s, offset, speed;
};

// Offset and speed at s by linear interpolation along `path` (sorted by s), held beyond its ends.
Waypoint interpolate(const std::vector<Waypoint>& path, double s) {
  const core::Bracket k = core::bracket(path, s, [](const Waypoint& w) { return w.s; });
  const Waypoint &a = path[k.lower], &b = path[k.upper];
  return {s, core::lerp(a.offset, b.offset, k.fraction), core::lerp(a.speed, b.speed, k.fraction)};
}

double percentile(const std::vector<double>& sorted, double q) {  // nearest rank
  if (sorted.empty()) return 0.0;
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

}  // namespace

void validate(const RecedingOptions& rh, const std::string& source) {
  if (!(rh.preview_time > 0.0) || !std::isfinite(rh.preview_time))
    throw InputError(source, "preview_time", number_text(rh.preview_time), "preview time must be a positive number of seconds");
  if (rh.horizon < 2) throw InputError(source, "horizon", std::to_string(rh.horizon), "the horizon needs at least 2 intervals");
  if (rh.step_solver.max_iterations < 1 || !(rh.step_solver.tolerance > 0.0) || !(rh.step_solver.max_cpu_time > 0.0))
    throw InputError(source, "rh.step_solver", "", "solver limits must be positive");
}

RecedingOptions receding_options_from(double preview_time, double sampling_time, const std::string& source) {
  RecedingOptions rh;
  if (!(preview_time > 0.0) || !std::isfinite(preview_time))
    throw InputError(source, "tp", number_text(preview_time), "preview time must be a positive number of seconds");
  if (!(sampling_time > 0.0) || !std::isfinite(sampling_time))
    throw InputError(source, "ts", number_text(sampling_time), "sampling time must be a positive number of seconds");
  const double ratio = preview_time / sampling_time;
  const double np = std::round(ratio);
  if (std::abs(ratio - np) > 1e-6 * std::max(1.0, ratio))
    throw InputError(source, "ts", number_text(sampling_time),
                     "is inconsistent with tp = " + number_text(preview_time) + ": Tp / Ts = " + number_text(ratio) +
                         " must be a whole number of intervals Np");
  if (np < 2.0)
    throw InputError(source, "ts", number_text(sampling_time),
                     "gives Np = " + number_text(np) + " with tp = " + number_text(preview_time) + "; Np must be at least 2");
  rh.preview_time = preview_time;
  rh.horizon = static_cast<int>(np);
  return rh;
}

std::vector<double> horizon_stations(const scenarios::Route& route, const HorizonStart& start, const RecedingOptions& rh) {
  const double spacing = start.speed * rh.preview_time / rh.horizon;
  const double remaining = route.length() - start.s;
  std::vector<double> s;
  if (remaining <= rh.horizon * spacing) {  // the route end is in view: shrink to it
    const int n = std::max(1, static_cast<int>(std::ceil(remaining / spacing - 1e-9)));
    for (int j = 0; j < n; ++j) s.push_back(start.s + remaining * j / n);
    s.push_back(route.length());
  } else {
    for (int j = 0; j <= rh.horizon; ++j) s.push_back(start.s + spacing * j);
  }
  return s;
}

ProblemSetup horizon_setup(const scenarios::Route& route, const HorizonStart& start, const PlannerOptions& options,
                           const RecedingOptions& rh) {
  const std::vector<double> s = horizon_stations(route, start, rh);
  ProblemSetup setup = station_setup(route, s, options);
  setup.y_lo.front() = setup.y_hi.front() = start.offset;
  setup.v_lo.front() = setup.v_hi.front() = start.speed;
  const auto& final_speed = route.scenario().final_speed;
  if (final_speed && s.back() == route.length()) setup.v_lo.back() = setup.v_hi.back() = *final_speed;
  setup.previous_point = start.previous_point;
  setup.initial_states = start.states;
  return setup;
}

HorizonStart route_start(const scenarios::Route& route) {
  HorizonStart start;
  start.offset = route.scenario().initial_offset;
  start.speed = route.scenario().initial_speed;
  start.previous_point = initial_previous_point(route);
  return start;
}

Plan plan_receding(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                   const NlpSolver& solver) {
  validate(options, route.scenario().source);
  validate(rh, route.scenario().source);
  const BandPassFilter lon = options.comfort.longitudinal_filter(), lat = options.comfort.lateral_filter();
  auto world = [&](double s, double offset) {
    const scenarios::CentrePoint c = route.at(s);
    return Eigen::Vector2d(c.position() + offset * c.left_normal());
  };

  HorizonStart state = route_start(route);
  std::vector<double> executed_s{state.s}, executed_offset{state.offset}, executed_speed{state.speed};
  std::vector<Waypoint> pending;  // the unexecuted part of the last successful plan
  RecedingReport report;
  report.preview_time = rh.preview_time;
  report.sampling_time = rh.sampling_time();
  report.horizon = rh.horizon;
  report.warm_start = rh.warm_start;
  std::vector<double> step_ms;
  int last_iterations = 0;
  std::string last_status;

  for (int step = 0; state.s < route.length(); ++step) {
    PlanningProblem problem(horizon_setup(route, state, options, rh));
    Eigen::VectorXd x0 = problem.initial_guess();
    if (rh.warm_start && !pending.empty()) {
      // The previous plan shifted by one step, interpolated onto the new stations.
      std::vector<Waypoint> path{{state.s, state.offset, state.speed}};
      path.insert(path.end(), pending.begin(), pending.end());
      const std::vector<double> s = horizon_stations(route, state, rh);
      Eigen::VectorXd xl, xu, gl, gu;
      problem.bounds(xl, xu, gl, gu);
      for (int k = 0; k < problem.stations(); ++k) {
        const Waypoint w = interpolate(path, s[static_cast<std::size_t>(k)]);
        x0(problem.y_index(k)) = std::clamp(w.offset, xl(problem.y_index(k)), xu(problem.y_index(k)));
        x0(problem.v_index(k)) = std::clamp(w.speed, xl(problem.v_index(k)), xu(problem.v_index(k)));
      }
      problem.complete_states(x0);
    }
    SolverOptions so = rh.step_solver;
    if (std::find(rh.inject_failures.begin(), rh.inject_failures.end(), step) != rh.inject_failures.end()) so.max_iterations = 1;
    const SolveResult result = solver.solve(problem, x0, so);
    step_ms.push_back(result.solve_time_s * 1000.0);
    report.iterations_total += result.iterations;
    last_iterations = result.iterations;
    last_status = result.status;
    StepRecord record;
    if (rh.on_step) {
      record.step = step;
      record.start = state;
      record.stations = horizon_stations(route, state, rh);
      record.result = result;
      record.fallback = !result.success;
    }
    if (result.success) {
      const std::vector<double> s = horizon_stations(route, state, rh);
      pending.clear();
      for (int k = 1; k < problem.stations(); ++k)
        pending.push_back({s[static_cast<std::size_t>(k)], result.x(problem.y_index(k)), result.x(problem.v_index(k))});
      if (rh.on_step) {
        record.offsets.push_back(state.offset);
        record.speeds.push_back(state.speed);
        for (const Waypoint& w : pending) record.offsets.push_back(w.offset), record.speeds.push_back(w.speed);
        if (options.objective == Objective::ms)
          for (int c = 0; c < 2; ++c) {
            record.predicted_next.longitudinal(c) = result.x(problem.state_index(1, 0, c));
            record.predicted_next.lateral(c) = result.x(problem.state_index(1, 1, c));
          }
      }
    } else {
      ++report.fallbacks;
      report.fallback_steps.push_back(step);
      if (pending.empty())
        throw PlanningError("receding-horizon step " + std::to_string(step) + " at s = " + number_text(state.s) +
                            " m failed (" + result.status + ") and no earlier plan is left to continue with");
    }
    if (rh.on_step) rh.on_step(record);

    // Execute the first step: advance the waypoint and both filters exactly.
    const Waypoint next = pending.front();
    pending.erase(pending.begin());
    const Eigen::Vector2d current = world(state.s, state.offset), ahead = world(next.s, next.offset);
    const auto seg = internal::segment_kinematics(state.previous_point.data(), current.data(), ahead.data(), state.speed, next.speed);
    double x_lon[2] = {state.states.longitudinal(0), state.states.longitudinal(1)}, x_lat[2] = {state.states.lateral(0), state.states.lateral(1)};
    double n_lon[2], n_lat[2];
    lon.step(x_lon, seg.ax, seg.dt, n_lon);
    lat.step(x_lat, seg.ay, seg.dt, n_lat);
    state.previous_point = current;
    state.s = next.s;
    state.offset = next.offset;
    state.speed = next.speed;
    state.states.longitudinal = {n_lon[0], n_lon[1]};
    state.states.lateral = {n_lat[0], n_lat[1]};
    executed_s.push_back(next.s);
    executed_offset.push_back(next.offset);
    executed_speed.push_back(next.speed);
    ++report.steps;
  }

  Plan plan = assemble_plan(route, options.objective, options.weight, options.comfort, executed_s, executed_offset,
                            executed_speed, initial_previous_point(route));
  plan.mode = "rh";
  std::vector<double> sorted = step_ms;
  std::sort(sorted.begin(), sorted.end());
  report.step_ms_median = percentile(sorted, 0.5);
  report.step_ms_p90 = percentile(sorted, 0.9);
  report.step_ms_p99 = percentile(sorted, 0.99);
  report.step_ms_max = sorted.empty() ? 0.0 : sorted.back();
  double total_s = 0.0;
  for (double ms : step_ms) total_s += ms / 1000.0;
  plan.solver.success = true;  // every step either converged or fell back; fallbacks are reported
  plan.solver.status = report.fallbacks ? "Completed_With_Fallbacks" : "Solve_Succeeded";
  plan.solver.message = std::to_string(report.steps) + " steps, " + std::to_string(report.fallbacks) + " fallbacks; last step " + last_status;
  plan.solver.iterations = last_iterations;
  plan.solver.solve_time_s = total_s;
  // J of the executed motion (each step's own objective covers only its horizon).
  plan.solver.objective = (options.objective == Objective::ms ? plan.metrics.d_ms : plan.metrics.d_ma) +
                          options.weight * plan.travel_time();
  plan.solver.solves = report.steps;
  plan.receding = report;
  return plan;
}

Plan plan_receding_for_target_time(const scenarios::Route& route, const PlannerOptions& options,
                                   const RecedingOptions& rh, double target, const NlpSolver& solver,
                                   const std::function<void(const std::string&)>& progress, const std::string& source) {
  struct Attempt {
    double log_weight = 0.0, travel_time = 0.0;
    Plan plan;
  };
  int runs = 0;
  const std::function<Attempt(double, const Attempt*)> run = [&](double log_w, const Attempt*) {
    PlannerOptions o = options;
    o.weight = std::exp(log_w);
    Attempt a{log_w, 0.0, plan_receding(route, o, rh, solver)};
    a.travel_time = a.plan.travel_time();
    ++runs;
    if (progress)
      progress("run " + std::to_string(runs) + ": W = " + number_text(o.weight) + ", T = " + number_text(a.travel_time) +
               " s (target " + number_text(target) + " s), " + std::to_string(a.plan.receding->steps) + " steps, " +
               std::to_string(a.plan.receding->fallbacks) + " fallbacks");
    return a;
  };
  bool converged = true;
  Attempt best = internal::search_weight<Attempt>(target, options.target_time_tolerance, options.weight, run, converged, source);
  best.plan.target_time = target;
  if (!converged) {
    best.plan.solver.success = false;
    best.plan.solver.message = "target-time search did not reach the tolerance; closest travel time " +
                               number_text(best.travel_time) + " s";
  }
  return best.plan;
}

Plan plan_route(const scenarios::Route& route, const PlannerOptions& options, const PlanRequest& request,
               const NlpSolver& solver, const std::function<void(const std::string&)>& progress) {
  if (request.mode == "rh") {
    RecedingOptions rh = receding_options_from(request.preview_time, request.sampling_time, request.source);
    rh.warm_start = request.warm_start;
    return request.target_time ? plan_receding_for_target_time(route, options, rh, *request.target_time, solver, progress, request.source)
                               : plan_receding(route, options, rh, solver);
  }
  if (request.mode != "integral") throw InputError(request.source, "mode", request.mode, "expected integral or rh");
  return request.target_time ? plan_for_target_time(route, options, *request.target_time, solver, progress, request.source)
                             : plan_integral(route, options, solver);
}

}  // namespace calmride::planner
