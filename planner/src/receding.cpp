#include "calmride/planner/receding.hpp"
#include "calmride/core/text.hpp"

#include "calmride/planner/kinematics.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "internal/receding_hooks.hpp"
#include "internal/segment.hpp"
#include "internal/stations.hpp"
#include "calmride/planner/weight_search.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::planner {
namespace {

struct Waypoint {
  double s, offset, speed;
};

// What a warm start does beyond the previous plan's last station (the horizon's new stations).
enum class Beyond { hold, extend };

// Offset and speed at s by linear interpolation along `path` (sorted by s), before its
// start held; beyond its end held, or extended along its last interval.
Waypoint interpolate(const std::vector<Waypoint>& path, double s, Beyond beyond) {
  if (beyond == Beyond::extend && path.size() >= 2 && s > path.back().s) {
    const Waypoint &a = path[path.size() - 2], &b = path.back();
    const double t = (s - b.s) / (b.s - a.s);
    return {s, b.offset + t * (b.offset - a.offset), b.speed + t * (b.speed - a.speed)};
  }
  const core::Bracket k = core::bracket(path, s, [](const Waypoint& w) { return w.s; });
  const Waypoint &a = path[k.lower], &b = path[k.upper];
  return {s, core::lerp(a.offset, b.offset, k.fraction), core::lerp(a.speed, b.speed, k.fraction)};
}

}  // namespace

void validate(const RecedingOptions& rh, const std::string& source) {
  if (!(rh.preview_time > 0.0) || !std::isfinite(rh.preview_time))
    throw InputError(source, "preview_time", number_text(rh.preview_time),
                     "preview time must be a positive number of seconds");
  if (rh.horizon < 2 || rh.horizon > 1000)
    throw InputError(source, "horizon", std::to_string(rh.horizon), "the horizon needs 2 to 1000 intervals");
  if (rh.step_solver.max_iterations < 1 || !(rh.step_solver.tolerance > 0.0) || !(rh.step_solver.max_cpu_time > 0.0))
    throw InputError(source, "rh.step_solver", "", "solver limits must be positive");
}

RecedingOptions receding_options_from(double preview_time, double sampling_time, const std::string& source) {
  RecedingOptions rh;
  if (!(preview_time > 0.0) || !std::isfinite(preview_time))
    throw InputError(source, "tp", number_text(preview_time), "preview time must be a positive number of seconds");
  if (!(sampling_time > 0.0) || !std::isfinite(sampling_time))
    throw InputError(source, "ts", number_text(sampling_time), "sampling time must be a positive number of seconds");
  // A step count is made from these: bound them before any conversion to int.
  if (sampling_time < 0.01)
    throw InputError(source, "ts", number_text(sampling_time), "sampling time must be at least 0.01 s");
  const double ratio = preview_time / sampling_time;
  if (ratio > 1000.0)
    throw InputError(source, "tp", number_text(preview_time),
                     "gives Np = Tp / Ts = " + number_text(ratio) + " with ts = " + number_text(sampling_time) +
                         "; at most 1000 intervals");
  const double np = std::round(ratio);
  if (std::abs(ratio - np) > 1e-6 * std::max(1.0, ratio))
    throw InputError(source, "ts", number_text(sampling_time),
                     "is inconsistent with tp = " + number_text(preview_time) + ": Tp / Ts = " + number_text(ratio) +
                         " must be a whole number of intervals Np");
  if (np < 2.0)
    throw InputError(
        source, "ts", number_text(sampling_time),
        "gives Np = " + number_text(np) + " with tp = " + number_text(preview_time) + "; Np must be at least 2");
  rh.preview_time = preview_time;
  rh.horizon = static_cast<int>(np);
  return rh;
}

std::vector<double> horizon_stations(const scenarios::Route& route, const HorizonStart& start,
                                     const RecedingOptions& rh) {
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
  ProblemSetup setup = internal::station_setup(route, s, options);
  setup.y_lo.front() = setup.y_hi.front() = start.offset;
  setup.v_lo.front() = setup.v_hi.front() = start.speed;
  const auto& final_speed = route.scenario().final_speed;
  if (s.back() == route.length()) {  // the route end is in view
    if (final_speed) setup.v_lo.back() = setup.v_hi.back() = *final_speed;
    internal::apply_end_conditions(setup, options.end, route);
  }
  setup.previous_point = start.previous_point;
  setup.initial_states = start.states;
  internal::pin_start_curvature(setup, start.curvature);
  return setup;
}

HorizonStart route_start(const scenarios::Route& route, KinematicsModel model) {
  HorizonStart start;
  start.offset = route.scenario().initial_offset;
  start.speed = route.scenario().initial_speed;
  start.previous_point = initial_previous_point(route, model);
  start.curvature = route_start_curvature(route);
  return start;
}

namespace {

// In the loop: a car executes each first interval (see plan_receding_in_loop).
struct Loop {
  const IntervalExecutor* execute = nullptr;
  double deadline_ms = 0.0;
  std::vector<ReplanRecord>* replans = nullptr;
  const std::function<const scenarios::Route&(double s)>* route_at = nullptr;
};

// One receding-horizon run: solve a step, execute its first interval, repeat.
class RecedingRun {
 public:
  RecedingRun(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
              const NlpSolver& solver, const internal::RecedingHooks& hooks, Loop loop = {})
      : route_(&route),
        options_(options),
        rh_(rh),
        solver_(solver),
        hooks_(hooks),
        loop_(loop),
        lon_(options.comfort.longitudinal_filter()),
        lat_(options.comfort.lateral_filter()),
        state_(route_start(route, options.kinematics)) {
    executed_s_.push_back(state_.s);
    executed_offset_.push_back(state_.offset);
    executed_speed_.push_back(state_.speed);
  }

  Plan run() {
    for (int step = 0; state_.s < route_->length(); ++step) {
      if (loop_.route_at && *loop_.route_at) route_ = &(*loop_.route_at)(state_.s);  // what the planner knows from here
      solve_step(step);
      if (loop_.execute) {
        if (!drive_first_interval()) break;
      } else {
        execute_first_interval();
      }
    }
    return finish();
  }

 private:
  Eigen::Vector2d world(double s, double offset) const {
    const scenarios::CentrePoint c = route_->at(s);
    return c.position() + offset * c.left_normal();
  }

  // The previous plan shifted by one step, interpolated onto the new stations;
  // the problem's own initial guess when there is none (or warm starts are off).
  // Beyond the previous plan, continuous kinematics extends its last interval: a held
  // offset puts a kink in the path there, which the jerk term prices at up to half the
  // step's cost, and the hardest step needed 11 % more factorisations (docs/PERFORMANCE.md).
  // The paper's formulation holds it, as the plans it reproduces were made.
  Eigen::VectorXd start_point(const PlanningProblem& problem, const std::vector<double>& s) const {
    Eigen::VectorXd x0 = problem.initial_guess();
    if (!rh_.warm_start || pending_.empty()) return x0;
    std::vector<Waypoint> path{{state_.s, state_.offset, state_.speed}};
    path.insert(path.end(), pending_.begin(), pending_.end());
    Eigen::VectorXd xl, xu, gl, gu;
    problem.bounds(xl, xu, gl, gu);
    const Beyond beyond = options_.kinematics == KinematicsModel::paper ? Beyond::hold : Beyond::extend;
    for (int k = 0; k < problem.stations(); ++k) {
      const Waypoint w = interpolate(path, s[static_cast<std::size_t>(k)], beyond);
      x0(problem.y_index(k)) = std::clamp(w.offset, xl(problem.y_index(k)), xu(problem.y_index(k)));
      x0(problem.v_index(k)) = std::clamp(w.speed, xl(problem.v_index(k)), xu(problem.v_index(k)));
    }
    problem.complete_states(x0);
    return x0;
  }

  // The previous step's multipliers shifted by one station onto `problem` (the
  // last station's repeated), as the previous plan is; null without a previous solve,
  // and for a problem without rows (MA without limits): there a start from the bound
  // multipliers alone was faster but stopped farther from the optimum (offsets up to
  // 6.6 mm from Ipopt's at the 1e-6 step tolerance, against 3.7 mm without it).
  const Duals* shifted_duals(const PlanningProblem& problem) {
    if (!rh_.warm_start || previous_stations_ == 0 || previous_.multipliers.size() == 0) return nullptr;
    const int stride = problem.num_variables() / problem.stations(), states = stride - 2, limits = problem.limit_rows();
    const int old_stations = previous_stations_, stations = problem.stations();
    shifted_.lower.setZero(problem.num_variables());
    shifted_.upper.setZero(problem.num_variables());
    for (int k = 0; k < stations; ++k) {
      const int from = std::min(k + 1, old_stations - 1);
      shifted_.lower.segment(k * stride, stride) = previous_.bound_lower.segment(from * stride, stride);
      shifted_.upper.segment(k * stride, stride) = previous_.bound_upper.segment(from * stride, stride);
    }
    // Rows: per segment the dynamics rows (from 0) and the limit rows (after the end row).
    const int old_limit_base = states * (old_stations - 1) + (previous_end_row_ >= 0 ? 1 : 0);
    shifted_.constraints.setZero(problem.num_constraints());
    for (int k = 0; k + 1 < stations; ++k) {
      const int from = std::min(k + 1, old_stations - 2);
      shifted_.constraints.segment(k * states, states) = previous_.multipliers.segment(from * states, states);
      if (limits > 0)
        shifted_.constraints.segment(problem.limit_row(k, 0), limits) =
            previous_.multipliers.segment(old_limit_base + limits * from, limits);
    }
    if (problem.end_row() >= 0 && previous_end_row_ >= 0)
      shifted_.constraints(problem.end_row()) = previous_.multipliers(previous_end_row_);
    return &shifted_;
  }

  // Solves the step from the current state; on success its solution becomes the
  // pending plan, on failure the previous pending plan is kept (a fallback).
  void solve_step(int step) {
    // In the loop the car passes stations of the previous plan: what lies behind it is no
    // guess for this step, nor what lies within a quarter step ahead (a fallback plan's
    // first segment from the car would be millimetres long, its curvature a kink).
    const double gap = 0.25 * state_.speed * rh_.sampling_time();
    pending_.erase(pending_.begin(), std::find_if(pending_.begin(), pending_.end(),
                                                  [&](const Waypoint& w) { return w.s > state_.s + gap; }));
    const std::vector<Waypoint> previous_plan = pending_;
    PlanningProblem problem(horizon_setup(*route_, state_, options_, rh_));
    const std::vector<double> s = horizon_stations(*route_, state_, rh_);
    SolverOptions so = rh_.step_solver;
    const auto& inject = hooks_.inject_failures;
    if (std::find(inject.begin(), inject.end(), step) != inject.end()) so.max_iterations = 1;
    SolveResult result = solver_.solve(problem, start_point(problem, s), so, shifted_duals(problem));
    const bool late = loop_.execute && result.solve_time_s * 1000.0 > loop_.deadline_ms;
    if (late && !pending_.empty()) result.status = SolveStatus::failed;  // too late to use: the previous plan goes on
    if (result.details.solver.find('>') != std::string::npos) ++report_.solver_fallbacks;
    step_ms_.push_back(result.solve_time_s * 1000.0);
    report_.iterations_total += result.iterations;
    last_iterations_ = result.iterations;
    last_status_ = result.details.status;
    last_solver_ = result.details.solver;
    if (result.usable()) {
      previous_ = result;
      previous_stations_ = problem.stations();
      previous_end_row_ = problem.end_row();
      pending_.clear();
      for (int k = 1; k < problem.stations(); ++k)
        pending_.push_back(
            {s[static_cast<std::size_t>(k)], result.x(problem.y_index(k)), result.x(problem.v_index(k))});
    } else {
      ++report_.fallbacks;
      report_.fallback_steps.push_back(step);
      if (pending_.empty())
        throw PlanningError("receding-horizon step " + std::to_string(step) + " at s = " + number_text(state_.s) +
                            " m failed (" + result.details.status + ") and no earlier plan is left to continue with");
    }
    if (hooks_.on_step) hooks_.on_step(record(step, s, problem, result));
    if (loop_.replans) {
      ReplanRecord r;
      r.t = t_, r.latency_ms = result.solve_time_s * 1000.0, r.status = result.details.status;
      r.fallback = !result.usable(), r.deadline_miss = late, r.s = state_.s;
      if (late)
        r.reason =
            "late: " + core::fixed(r.latency_ms, 1) + " ms > deadline " + core::fixed(loop_.deadline_ms, 1) + " ms";
      else if (r.fallback)
        r.reason = "solver: " + result.details.status;
      r.offset = pending_.front().offset, r.speed = pending_.front().speed;
      if (!previous_plan.empty() && !r.fallback) {
        std::vector<Waypoint> before{{state_.s, state_.offset, state_.speed}};
        before.insert(before.end(), previous_plan.begin(), previous_plan.end());
        const Waypoint was = interpolate(before, pending_.front().s, Beyond::hold);
        r.jump_offset = r.offset - was.offset, r.jump_speed = r.speed - was.speed;
      }
      loop_.replans->push_back(r);
    }
  }

  internal::StepRecord record(int step, const std::vector<double>& s, const PlanningProblem& problem,
                              const SolveResult& result) const {
    internal::StepRecord r;
    r.step = step;
    r.start = state_;
    r.stations = s;
    r.result = result;
    r.fallback = !result.usable();
    if (r.fallback) return r;
    r.offsets.push_back(state_.offset);
    r.speeds.push_back(state_.speed);
    for (const Waypoint& w : pending_) r.offsets.push_back(w.offset), r.speeds.push_back(w.speed);
    if (options_.objective == Objective::ms)
      for (int c = 0; c < 2; ++c) {
        r.predicted_next.longitudinal(c) = result.x(problem.state_index(1, 0, c));
        r.predicted_next.lateral(c) = result.x(problem.state_index(1, 1, c));
      }
    return r;
  }

  // Executes the pending plan's first interval: advances the waypoint and both filters exactly.
  void execute_first_interval() {
    const Waypoint next = pending_.front();
    pending_.erase(pending_.begin());
    const Eigen::Vector2d current = world(state_.s, state_.offset), ahead = world(next.s, next.offset);
    const auto seg = internal::segment_kinematics_in(options_.kinematics, state_.previous_point.data(), current.data(),
                                                     ahead.data(), state_.speed, next.speed);
    const FilterStates states = advanced(state_.states, seg.ax, seg.ay, seg.dt);
    if (!pending_.empty()) {  // the plan's path curvature where the next step starts
      const Eigen::Vector2d after = world(pending_.front().s, pending_.front().offset);
      state_.curvature = internal::station_curvature(current.data(), ahead.data(), after.data());
    }
    state_.previous_point = current;
    state_.s = next.s;
    state_.offset = next.offset;
    state_.speed = next.speed;
    state_.states = states;
    record_executed(next);
    ++report_.steps;
  }

  // Both band-pass filters' states after holding (ax, ay) for dt (exact ZOH step).
  FilterStates advanced(const FilterStates& from, double ax, double ay, double dt) const {
    const double x_lon[2] = {from.longitudinal(0), from.longitudinal(1)}, x_lat[2] = {from.lateral(0), from.lateral(1)};
    double n_lon[2], n_lat[2];
    lon_.step(x_lon, ax, dt, n_lon);
    lat_.step(x_lat, ay, dt, n_lat);
    FilterStates to;
    to.longitudinal = {n_lon[0], n_lon[1]};
    to.lateral = {n_lat[0], n_lat[1]};
    return to;
  }

  void record_executed(const Waypoint& w) {
    executed_s_.push_back(w.s);
    executed_offset_.push_back(w.offset);
    executed_speed_.push_back(w.speed);
  }

  // The car drives the pending plan's first interval (all of it when it reaches the
  // route end); the next step starts where the car is. False when the drive is over.
  bool drive_first_interval() {
    std::vector<double> s{state_.s}, offsets{state_.offset}, speeds{state_.speed};
    for (const Waypoint& w : pending_) s.push_back(w.s), offsets.push_back(w.offset), speeds.push_back(w.speed);
    Plan horizon = assemble_plan(*route_, options_.objective, options_.weight, options_.comfort, s, offsets, speeds,
                                 state_.previous_point, options_.kinematics);
    for (PlanRow& row : horizon.rows) row.t += t_;
    const bool last = pending_.back().s >= route_->length() - 1e-9;
    const double t_next = horizon.rows[1].t;
    const ExecutedInterval e = (*loop_.execute)(horizon, t_, t_next, last);
    ++report_.steps;
    if (last || e.stopped) {
      if (last && !e.stopped)  // the rest of the last horizon is what the car drove to the end
        for (const Waypoint& w : pending_) record_executed(w);
      return false;
    }
    const FilterStates states = advanced(state_.states, e.ax, e.ay, t_next - t_);
    state_ = e.reached;
    // The planner starts inside its bounds and ahead of its last start.
    state_.s = std::max(state_.s, executed_s_.back() + 0.01);
    state_.offset = std::clamp(state_.offset, route_->y_min_at(state_.s), route_->y_max_at(state_.s));
    state_.speed = std::clamp(state_.speed, route_->v_min_at(state_.s), route_->v_max_at(state_.s));
    state_.states = states;
    t_ = t_next;
    if (state_.s >= route_->length() - 0.01) return false;
    record_executed({state_.s, state_.offset, state_.speed});
    return true;
  }

  Plan finish() {
    Plan plan =
        assemble_plan(*route_, options_.objective, options_.weight, options_.comfort, executed_s_, executed_offset_,
                      executed_speed_, initial_previous_point(*route_, options_.kinematics), options_.kinematics);
    plan.mode = PlanOrigin::rh;
    plan.jerk_weight = jerk_weight_of(options_);
    report_.preview_time = rh_.preview_time;
    report_.sampling_time = rh_.sampling_time();
    report_.horizon = rh_.horizon;
    report_.warm_start = rh_.warm_start;
    std::vector<double> sorted = step_ms_;
    std::sort(sorted.begin(), sorted.end());
    report_.step_ms_median = core::nearest_rank(sorted, 0.5);
    report_.step_ms_p90 = core::nearest_rank(sorted, 0.9);
    report_.step_ms_p99 = core::nearest_rank(sorted, 0.99);
    report_.step_ms_max = sorted.empty() ? 0.0 : sorted.back();
    double total_s = 0.0;
    for (double ms : step_ms_) total_s += ms / 1000.0;
    plan.solver.success = true;  // every step either converged or fell back; fallbacks are reported
    plan.solver.status = report_.fallbacks ? "Completed_With_Fallbacks" : "Solve_Succeeded";
    plan.solver.message = std::to_string(report_.steps) + " steps, " + std::to_string(report_.fallbacks) +
                          " fallbacks; last step " + last_status_;
    plan.solver.iterations = last_iterations_;
    plan.solver.solve_time_s = total_s;
    // J of the executed motion (each step's own objective covers only its horizon).
    plan.solver.objective = (options_.objective == Objective::ms ? plan.metrics.d_ms : plan.metrics.d_ma) +
                            options_.weight * plan.travel_time();
    plan.solver.solves = report_.steps;
    plan.solver.name = last_solver_;
    plan.receding = report_;
    return plan;
  }

  const scenarios::Route*
      route_;  // as the planner knows it (in the loop, speed limits revealed late); same geometry throughout
  const PlannerOptions& options_;
  const RecedingOptions& rh_;
  const NlpSolver& solver_;
  const internal::RecedingHooks& hooks_;
  const Loop loop_;
  double t_ = 0.0;  // s, the time of the current step (in the loop)
  const BandPassFilter lon_, lat_;
  HorizonStart state_;
  std::vector<double> executed_s_, executed_offset_, executed_speed_;
  std::vector<Waypoint> pending_;  // the unexecuted part of the last successful plan
  SolveResult previous_;           // the last successful step's solution (its multipliers start the next)
  int previous_stations_ = 0, previous_end_row_ = -1;  // its problem's layout
  Duals shifted_;
  RecedingReport report_;
  std::vector<double> step_ms_;
  int last_iterations_ = 0;
  std::string last_status_, last_solver_;
};

}  // namespace

namespace internal {
Plan plan_receding(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                   const NlpSolver& solver, const RecedingHooks& hooks) {
  validate(options, route.scenario().source);
  validate(rh, route.scenario().source);
  return RecedingRun(route, options, rh, solver, hooks).run();
}
}  // namespace internal

Plan plan_receding(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                   const NlpSolver& solver) {
  return internal::plan_receding(route, options, rh, solver, {});
}

Plan plan_receding_in_loop(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                           const NlpSolver& solver, const IntervalExecutor& execute, const LoopOptions& loop,
                           std::vector<ReplanRecord>& replans) {
  validate(options, route.scenario().source);
  validate(rh, route.scenario().source);
  if (!(loop.deadline_ms >= 0.0))
    throw InputError(route.scenario().source, "deadline_ms", number_text(loop.deadline_ms), "must not be negative");
  const internal::RecedingHooks none;
  const double deadline = loop.deadline_ms > 0.0 ? loop.deadline_ms : rh.sampling_time() * 1000.0;
  Plan plan = RecedingRun(route, options, rh, solver, none, {&execute, deadline, &replans, &loop.route_at}).run();
  plan.mode = PlanOrigin::drive;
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
      progress("run " + std::to_string(runs) + ": W = " + core::fixed(o.weight, 4) +
               ", T = " + core::fixed(a.travel_time, 2) + " s (target " + number_text(target) + " s), " +
               std::to_string(a.plan.receding->steps) + " steps, " + std::to_string(a.plan.receding->fallbacks) +
               " fallbacks");
    return a;
  };
  bool converged = true;
  Attempt best = search_weight<Attempt>(target, options.target_time_tolerance, options.weight, run, converged, source);
  best.plan.target_time = target;
  if (!converged) {
    best.plan.solver.success = false;
    best.plan.solver.message =
        "target-time search did not reach the tolerance; closest travel time " + number_text(best.travel_time) + " s";
  }
  return best.plan;
}

Plan plan_route(const scenarios::Route& route, const PlannerOptions& options, const PlanRequest& request,
                const NlpSolver& solver, const std::function<void(const std::string&)>& progress) {
  if (request.mode == PlanMode::rh) {
    RecedingOptions rh = receding_options_from(request.preview_time, request.sampling_time, request.source);
    rh.warm_start = request.warm_start;
    return request.target_time ? plan_receding_for_target_time(route, options, rh, *request.target_time, solver,
                                                               progress, request.source)
                               : plan_receding(route, options, rh, solver);
  }
  return request.target_time
             ? plan_for_target_time(route, options, *request.target_time, solver, progress, request.source)
             : plan_integral(route, options, solver);
}

}  // namespace calmride::planner
