// calmride drive: a planner in the loop with the simulated car, ours (the
// receding-horizon planner) or another process's (docs/PROTOCOL.md).
#include "planner_process.hpp"
#include "planner_protocol.hpp"
#include "run_service.hpp"
#include "service_parts.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/weight_search.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

namespace calmride::app {
using core::fixed;

namespace {

// The car's state as the planner is told it: the log row `latency` before the
// re-plan (the car as it is now without latency), with biases and seeded noise;
// accelerations are the means since the previous estimate.
class Estimator {
 public:
  // A state that is not finite reaches neither a solver nor the protocol (where it
  // would be "nan", not JSON): the drive ends as an internal failure, saying why.
  static void require_finite(const protocol::CarState& c) {
    for (const double v : {c.x, c.y, c.heading, c.course, c.v, c.ax, c.ay, c.yaw_rate, c.s, c.offset})
      if (!std::isfinite(v))
        throw std::runtime_error("the estimated state at t = " + fixed(c.t, 2) + " s is not finite (x " +
                                 number_text(c.x) + ", y " + number_text(c.y) + ", v " + number_text(c.v) +
                                 "): the simulated car left the road's numbers");
  }

  Estimator(const scenarios::Route& route, const tracking::EstimationErrors& errors, std::uint64_t seed)
      : lane_(scenarios::centre_line(route)), e_(errors), rng_(seed) {}

  const scenarios::Polyline& lane() const { return lane_; }

  protocol::CarState at(const tracking::ClosedLoop& loop, double t) {
    const std::vector<tracking::LogRow>& rows = loop.log().rows;
    const double seen = t - e_.latency;
    std::size_t k_seen = rows.size() - 1;
    while (k_seen > 0 && rows[k_seen].t > seen + 1e-9) --k_seen;
    const vehicle::State& now = loop.state();  // the log's last row is one log interval old
    const bool current = e_.latency <= 0.0;
    const tracking::LogRow& r = rows[k_seen];
    protocol::CarState c;
    c.t = t;
    c.x = (current ? now.position.x() : r.x) + e_.position_bias_x + e_.position_noise * normal_(rng_);
    c.y = (current ? now.position.y() : r.y) + e_.position_bias_y + e_.position_noise * normal_(rng_);
    c.heading = (current ? now.heading : r.heading) + e_.heading_bias + e_.heading_noise * normal_(rng_);
    // The direction of travel: the body's slip angle now, or the log's last 10 ms of motion.
    const double slip =
        current ? std::atan2(now.lateral_speed, std::max(now.speed, 0.1))
        : k_seen > 0
            ? std::remainder(std::atan2(r.y - rows[k_seen - 1].y, r.x - rows[k_seen - 1].x) - r.heading, core::kTwoPi)
            : 0.0;
    c.course = c.heading + slip;
    c.v = (current ? now.speed : r.v) + e_.speed_bias + e_.speed_noise * normal_(rng_);
    c.yaw_rate = current ? now.yaw_rate : r.yaw_rate;
    const scenarios::PathErrors where = lane_.errors_near({c.x, c.y}, c.heading, hint_, 10, 60);
    hint_ = where.segment;
    c.s = where.along, c.offset = where.lateral;
    // Mean measured accelerations since the previous estimate (seen `latency` late): the log's 100 Hz rows.
    int n = 0;
    for (std::size_t k = k_seen + 1; k-- > 0 && rows[k].t > since_ - e_.latency + 1e-9; ++n) {
      c.ax += rows[k].ax + e_.accel_bias + e_.accel_noise * normal_(rng_);
      c.ay += rows[k].ay + e_.accel_bias + e_.accel_noise * normal_(rng_);
    }
    if (n) c.ax /= n, c.ay /= n;
    since_ = t;
    require_finite(c);
    return c;
  }

 private:
  const scenarios::Polyline lane_;
  const tracking::EstimationErrors e_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::size_t hint_ = 0;
  double since_ = 0.0;  // s, the previous estimate's time
};

// The offset and speed of `plan` at station s (its first or last row outside it).
std::pair<double, double> offset_and_speed_at(const planner::Plan& plan, double s) {
  std::vector<double> stations;
  for (const planner::PlanRow& r : plan.rows) stations.push_back(r.s);
  const core::Bracket b = core::bracket(stations, s);
  const planner::PlanRow &lo = plan.rows[b.lower], &hi = plan.rows[b.upper];
  return {core::lerp(lo.offset, hi.offset, b.fraction), core::lerp(lo.v, hi.v, b.fraction)};
}

// What a drive runs on: the road as it is and as the planner learns it, the car, the disturbances.
struct DriveSetting {
  std::vector<scenarios::Route> known;  // known[k]: the road with the first k changes (by s_start) revealed
  tracking::Disturbances disturbances;
  TrackSpec car;  // the actuator overrides applied
  tracking::SimOptions sim;
  // Every speed-limit change applied: the road the car and the verdict meet.
  const scenarios::Route& truth() const { return known.back(); }
  // The road as the planner knows it with the car at station s and a preview of `preview_m` ahead (m).
  const scenarios::Route& known_at(double s, double preview_m) const {
    std::size_t k = 0;
    for (const tracking::SpeedLimitChange& c : disturbances.speed_limits) {
      if (s < c.s_start - c.revealed_m.value_or(preview_m)) break;
      ++k;
    }
    return known[k];
  }
};

DriveSetting setting_for(const DriveSpec& spec, const scenarios::Route& base) {
  tracking::Disturbances d = disturbances_for(spec, base);
  DriveSetting w{{}, d, spec.track, simulation_on(base)};
  for (std::size_t k = 0; k <= d.speed_limits.size(); ++k)
    w.known.push_back(tracking::route_with_limits(base, d.speed_limits, k));
  w.car.vehicle = tracking::with_actuators(spec.track.vehicle, d);
  if (d.affects_road())
    w.sim.conditions = std::make_shared<const tracking::RoadConditions>(base, d, w.car.vehicle.friction);
  return w;
}

namespace {
// The heading (rad) and path curvature (1/m) a re-plan starts with at the car's position.
struct StartArc {
  double heading = 0.0, curvature = 0.0;
};
// Continuous plans: the followed plan's, at the car's station (linear between rows).
// Not the car's course and yaw rate: the plan then adopts the controller's
// transients (its first interval is pinned to them) and the loop gain exceeds one:
// pinned to the yaw rate, the s-bend MS drive at W 2 spun at t = 10 s; with the
// course and the plan's curvature it stayed on the road but its executed offsets
// left the open-loop plan's by 0.20 m (0.05 m this way). The paper's polyline has no
// heading or curvature at a station: the car's course and yaw-rate curvature.
StartArc start_arc(const planner::Plan& plan, const protocol::CarState& c) {
  if (plan.kinematics == planner::KinematicsModel::paper) return {c.course, c.yaw_rate / std::max(c.v, 1.0)};
  std::vector<double> stations;
  for (const planner::PlanRow& r : plan.rows) stations.push_back(r.s);
  const core::Bracket b = core::bracket(stations, c.s);
  const planner::PlanRow &lo = plan.rows[b.lower], &hi = plan.rows[b.upper];
  return {lo.heading + b.fraction * std::remainder(hi.heading - lo.heading, core::kTwoPi),
          core::lerp(lo.curvature, hi.curvature, b.fraction)};
}
}  // namespace

// calmride's receding-horizon planner, each first interval driven by the car.
DriveResult drive_receding(const DriveSpec& spec, const DriveSetting& w, const Progress& progress) {
  const scenarios::Route& route = w.known.front();
  const planner::PlannerOptions options = planner_options(spec.plan, route);
  planner::RecedingOptions rh =
      planner::receding_options_from(spec.plan.request.preview_time, spec.plan.request.sampling_time, spec.plan.source);
  rh.warm_start = spec.plan.request.warm_start;
  const ChosenSolver solver(options.solver_choice);
  const TrackSpec& car = w.car;
  const tracking::SimOptions& sim = w.sim;
  Estimator estimator(route, w.disturbances.estimation, spec.seed);

  std::unique_ptr<tracking::ClosedLoop> loop;
  std::vector<planner::Plan> kept;
  double start_speed = route.scenario().initial_speed;  // m/s, of the coming step
  const planner::IntervalExecutor execute = [&](const planner::Plan& horizon, double t, double t_next, bool last) {
    if (!loop)
      loop = std::make_unique<tracking::ClosedLoop>(horizon, car.vehicle, car.model, car.controller, car.gains, sim);
    loop->follow(horizon, last);
    if (spec.keep_plans) kept.push_back(horizon);
    planner::ExecutedInterval e;
    e.stopped = !loop->run_until(last ? std::numeric_limits<double>::infinity() : t_next) && !loop->log().completed();
    if (last || e.stopped) return e;
    const protocol::CarState c = estimator.at(*loop, t_next);
    e.reached.s = c.s, e.reached.offset = c.offset, e.reached.speed = c.v;
    start_speed = c.v;
    const StartArc arc = start_arc(horizon, c);
    // The waypoint before: as far back as the car travelled since the last re-plan,
    // along the start arc, so the first segment leaves the way the car travels. Not
    // the previous estimate: the plan then reads that estimate's error as a heading
    // over a whole step and extrapolates it, the car follows, and the next plan
    // overshoots the other way: plan jumps alternate in sign and grow by about 1.5
    // per re-plan (MS, Ts 0.5 s, 2 cm position noise: off the road in 5 s).
    const double step = std::max(c.v * (t_next - t), 0.01);
    const double back = arc.heading - 0.5 * arc.curvature * step;
    e.reached.previous_point = Eigen::Vector2d(c.x, c.y) - step * Eigen::Vector2d(std::cos(back), std::sin(back));
    e.reached.curvature = arc.curvature;
    e.ax = c.ax, e.ay = c.ay;
    if (progress)
      progress("t = " + fixed(t_next, 1) + " s, s = " + fixed(c.s, 1) + " m of " + fixed(route.length(), 0));
    return e;
  };
  DriveResult r;
  planner::LoopOptions loop_options{spec.deadline_ms, {}};
  // The preview D_p = v Tp from the speed the step starts with (the estimate's).
  if (!w.disturbances.speed_limits.empty())
    loop_options.route_at = [&](double s) -> const scenarios::Route& {
      return w.known_at(s, start_speed * rh.preview_time);
    };
  r.executed = planner::plan_receding_in_loop(route, options, rh, solver.get(), execute, loop_options, r.replans);
  r.tracked.log = loop->finish();
  r.plans = std::move(kept);
  return r;
}

// What was driven of each plan, as one plan on the route's stations: at each
// station the offset and speed of the plan that was followed when it passed
// there (each plan from its start until the next took over, the last to its
// end), timed again by calmride's kinematics. The route's stations, not the
// plans' rows: the pieces' own points can lie centimetres apart where one plan
// hands over to the next (each starts where the car is), and their kinks would
// be judged as planned motion.
// A superseded plan keeps only the rows executed_plan reads: up to the first at or
// after the time it was replaced (a hostile planner's long answers, kept whole, grew
// memory without bound: 693 MB after 87 re-plans).
void keep_executed_part(planner::Plan& plan, double replaced_at) {
  std::size_t keep = 0;
  while (keep < plan.rows.size() && plan.rows[keep].t < replaced_at) ++keep;
  keep = std::max<std::size_t>(keep + 1, 2);  // and the row at or after it, for interpolation
  if (keep >= plan.rows.size()) return;
  plan.rows.resize(keep);
  plan.rows.shrink_to_fit();
}

planner::Plan executed_plan(const std::vector<planner::Plan>& plans, const std::vector<double>& taken_over,
                            const scenarios::Route& route, const PlanSpec& spec) {
  std::vector<double> s, offsets, speeds;
  const std::vector<scenarios::Station>& stations = route.stations();
  std::size_t j = 0;
  for (std::size_t k = 0; k < plans.size(); ++k) {
    const planner::Plan& p = plans[k];
    std::vector<double> times, along;
    for (const planner::PlanRow& row : p.rows) times.push_back(row.t), along.push_back(row.s);
    const bool final = k + 1 == plans.size();
    const double s_end = final ? p.rows.back().s : [&] {
      const core::Bracket b = core::bracket(times, taken_over[k + 1]);
      return core::lerp(along[b.lower], along[b.upper], b.fraction);
    }();
    if (s.empty()) {  // the route start
      s.push_back(p.rows.front().s), offsets.push_back(p.rows.front().offset), speeds.push_back(p.rows.front().v);
    }
    for (; j < stations.size() && stations[j].s <= s_end + 0.01; ++j) {  // 1 cm: projected ends fall short by rounding
      if (stations[j].s < s.back() + 0.5) continue;
      const auto [offset, v] = offset_and_speed_at(p, stations[j].s);
      s.push_back(stations[j].s), offsets.push_back(offset), speeds.push_back(v);
    }
  }
  const planner::PlanRow& first = plans.front().rows.front();
  const double spacing = s.size() > 1 ? s[1] - s[0] : 1.0;
  const Eigen::Vector2d behind =
      Eigen::Vector2d(first.x, first.y) - spacing * Eigen::Vector2d(std::cos(first.heading), std::sin(first.heading));
  planner::Plan plan = planner::assemble_plan(route, spec.objective, spec.weight.value_or(0.0),
                                              planner::ComfortSettings{}, s, offsets, speeds, behind);
  plan.mode = planner::PlanOrigin::drive;
  plan.solver.success = true;
  plan.solver.name = "external";
  plan.solver.status = "Drive_Completed";
  plan.solver.solves = static_cast<int>(plans.size());
  return plan;
}

using Clock = PlannerProcess::Clock;
Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Another process's planner over the protocol: started, asked for plans, ended.
class ExternalPlanner {
 public:
  ExternalPlanner(const DriveSpec& spec, const DriveSetting& w, const Estimator& estimator)
      : spec_(spec),
        w_(w),
        route_(w.truth()),
        estimator_(estimator),
        who_("planner `" + spec.planner_cmd + "`"),
        process_(spec.planner_cmd) {}

  // The failure to throw, with how the process ended (once: a reason may already say it).
  PlanningFailure failed(const std::string& why) {
    process_.close(std::chrono::milliseconds(200));
    const std::string status = " (" + process_.exit_status() + ")";
    const bool said =
        why.size() >= status.size() && why.compare(why.size() - status.size(), status.size(), status) == 0;
    return PlanningFailure(who_ + " " + why + (said ? "" : status));
  }

  // Sends start and reads ready, or throws.
  void start() {
    const Clock::time_point deadline = Clock::now() + seconds(spec_.start_timeout_s);
    // Read even when the write fails: a planner that already wrote and exited
    // (or never started) is judged by what it wrote and how it ended.
    const bool sent = process_.write_line(json_text(protocol::start_message(route_.scenario().name, w_.car.vehicle,
                                                                            spec_.replan_period, spec_.preview_s)),
                                          deadline);
    switch (process_.read_line(line_, deadline)) {
      case PlannerProcess::Read::line:
        if (const auto error = protocol::ready_error(line_))
          throw failed("answered start wrongly: " + core::one_line(*error));
        return;
      case PlannerProcess::Read::timeout:
        throw failed(sent ? "did not answer start within " + number_text(spec_.start_timeout_s) + " s"
                          : "did not read the start message");
      case PlannerProcess::Read::closed:
        throw failed("ended before answering start");
      case PlannerProcess::Read::too_long:
        throw failed("answered start with a line over 16 MiB");
    }
  }

  // One request; the record says what came back. The answer's plan when usable.
  std::optional<planner::Plan> ask(const protocol::CarState& state, double deadline, planner::ReplanRecord& record) {
    record.t = state.t, record.s = state.s;
    const int discarded = process_.discard_pending();
    ++seq_;
    const Clock::time_point sent = Clock::now(), until = sent + seconds(deadline);
    const auto result = [&](const std::string& status, const std::string& reason) {
      record.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
      record.status = status,
      record.reason =
          core::one_line(reason + (discarded ? " (" + std::to_string(discarded) + " unasked lines discarded)" : ""));
      record.fallback = true;
      return std::optional<planner::Plan>();
    };
    const std::string request = protocol::plan_request_line(
        seq_, state, w_.known_at(state.s, spec_.preview_s * route_.v_max_at(state.s)), spec_.preview_s, deadline);
    if (!process_.write_line(request, until))
      return result("crashed", "the planner does not read its input (" + process_.exit_status() + ")");
    for (;;) {
      switch (process_.read_line(line_, until)) {
        case PlannerProcess::Read::timeout:
          record.deadline_miss = true;
          return result("late", "no answer within the deadline " + fixed(deadline * 1000.0, 1) + " ms");
        case PlannerProcess::Read::closed:
          return result("crashed", "the planner ended (" + process_.exit_status() + ")");
        case PlannerProcess::Read::too_long:
          return result("malformed", "an answer over 16 MiB");
        case PlannerProcess::Read::line:
          break;
      }
      protocol::Answer a = protocol::parse_answer(line_, seq_, state, route_, estimator_.lane());
      if (a.stale()) continue;  // an earlier request's late answer
      record.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
      if (!a.plan) return result(a.error.rfind("malformed", 0) == 0 ? "malformed" : "wrong-schema", a.error);
      record.status = "ok";
      if (discarded) record.reason = std::to_string(discarded) + " unasked lines discarded";
      return a.plan;
    }
  }

  void end() {
    process_.write_line(json_text(protocol::end_message()), Clock::now() + std::chrono::milliseconds(500));
    process_.close();
  }

 private:
  const DriveSpec& spec_;
  const DriveSetting& w_;
  const scenarios::Route& route_;  // its geometry; the planner is told the speed limits it knows
  const Estimator& estimator_;
  std::string who_;
  PlannerProcess process_;
  std::string line_;
  long seq_ = 0;
};

// Another process's planner, asked every replan period over the protocol.
DriveResult drive_external(const DriveSpec& spec, const DriveSetting& w, const Progress& progress) {
  const scenarios::Route& route = w.truth();
  const double deadline_s = spec.deadline_ms > 0.0 ? spec.deadline_ms / 1000.0 : spec.replan_period;
  const TrackSpec& car = w.car;
  Estimator estimator(route, w.disturbances.estimation, spec.seed);
  ExternalPlanner external(spec, w, estimator);
  external.start();

  // The first plan, from the route start: the car is placed on it.
  std::vector<planner::Plan> plans;
  std::vector<double> taken_over;
  DriveResult r;
  const scenarios::Station& first = route.stations().front();
  protocol::CarState state;
  state.x = first.centre.x, state.y = first.centre.y, state.heading = first.centre.heading;
  state.v = route.scenario().initial_speed, state.s = 0.0;
  planner::ReplanRecord record;
  std::optional<planner::Plan> plan = external.ask(state, spec.start_timeout_s, record);
  r.replans.push_back(record);
  if (!plan) throw external.failed("gave no usable first plan: " + record.reason);
  const auto reaches_end = [&](const planner::Plan& p) { return p.rows.back().s >= route.length() - 0.5; };
  tracking::ClosedLoop loop(*plan, car.vehicle, car.model, car.controller, car.gains, w.sim);
  bool last = reaches_end(*plan);
  loop.follow(*plan, last);
  r.replans.back().offset = plan->rows[1].offset, r.replans.back().speed = plan->rows[1].v;
  plans.push_back(std::move(*plan)), taken_over.push_back(0.0);
  int misses = 0;
  const double time_limit =
      60.0 + 2.0 * route.length();  // s: a mean speed below 0.5 m/s (a planner that stops the car for good)
  for (double t = spec.replan_period;; t += spec.replan_period) {
    if (t > time_limit)
      throw external.failed("did not bring the car to the route end within " + fixed(time_limit, 0) + " s");
    const planner::Plan& current = plans.back();
    if (last && current.rows.back().t <= t) {  // the car drives the last plan to the route end
      loop.run_until(std::numeric_limits<double>::infinity());
      break;
    }
    if (!loop.run_until(t)) break;
    state = estimator.at(loop, t);
    if (progress) progress("t = " + fixed(t, 1) + " s, s = " + fixed(state.s, 1) + " m of " + fixed(route.length(), 0));
    record = {};
    plan = external.ask(state, deadline_s, record);
    if (plan) {
      record.offset = plan->rows[1].offset, record.speed = plan->rows[1].v;
      const auto [was_offset, was_speed] = offset_and_speed_at(current, plan->rows[1].s);
      record.jump_offset = record.offset - was_offset, record.jump_speed = record.speed - was_speed;
      last = reaches_end(*plan);
      loop.follow(*plan, last);
      plans.push_back(std::move(*plan)), taken_over.push_back(t);
      if (!spec.keep_plans) keep_executed_part(plans[plans.size() - 2], t);
      misses = 0;
    } else if (++misses >= spec.max_misses) {
      throw external.failed("gave " + std::to_string(misses) +
                            " unusable answers in a row, the last at t = " + fixed(t, 2) + " s: " + record.reason);
    }
    r.replans.push_back(record);
  }
  external.end();
  r.executed = executed_plan(plans, taken_over, route, spec.plan);
  r.tracked.log = loop.finish();
  if (spec.keep_plans) r.plans = std::move(plans);
  return r;
}

}  // namespace

tracking::Disturbances disturbances_for(const DriveSpec& spec, const scenarios::Route& route) {
  const scenarios::Scenario& scenario = route.scenario();
  nlohmann::json merged = nlohmann::json::object();
  const auto over = [&](const nlohmann::json& doc, const std::string& source) {
    tracking::check_on_route(tracking::disturbances_from_json(doc, source), route,
                             source);  // each alone, so errors name it
    for (const auto& [key, value] : doc.items()) merged[key] = value;
  };
  // Null where none are given (a scenario's or a request's); a file must hold an object.
  if (!scenario.disturbances.is_null()) over(scenario.disturbances, scenario.source + " (disturbances)");
  if (!spec.disturbances_file.empty()) over(read_json_file(spec.disturbances_file), spec.disturbances_file);
  if (!spec.disturbances.is_null()) over(spec.disturbances, spec.plan.source + " (disturbances)");
  return tracking::disturbances_from_json(merged, "disturbances");
}

// Whole drives with W searched so that the executed travel time meets the
// target (as plan --target-time searches over plans).
DriveResult drive_for_target_time(const DriveSpec& spec, const DriveSetting& w, const Progress& progress) {
  const double target = *spec.plan.request.target_time;
  struct Attempt {
    double log_weight = 0.0, travel_time = 0.0;
    DriveResult result;
  };
  int drives = 0;
  const std::function<Attempt(double, const Attempt*)> attempt = [&](double log_w, const Attempt*) {
    DriveSpec at = spec;
    at.plan.weight = std::exp(log_w);
    at.plan.request.target_time.reset(), at.plan.search_start_weight.reset();
    Attempt a{log_w, 0.0, drive_receding(at, w, {})};
    a.travel_time = a.result.executed.travel_time();
    if (progress)
      progress("drive " + std::to_string(++drives) + ": W = " + fixed(*at.plan.weight, 4) +
               ", T = " + fixed(a.travel_time, 2) + " s (target " + number_text(target) + " s)");
    return a;
  };
  const planner::PlannerOptions options = planner_options(spec.plan, w.known.front());
  bool converged = true;
  Attempt best = planner::search_weight<Attempt>(target, options.target_time_tolerance, options.weight, attempt,
                                                 converged, spec.plan.source);
  best.result.executed.weight = std::exp(best.log_weight);
  best.result.executed.target_time = target;
  if (!converged)
    throw PlanningFailure("the target-time search over drives did not reach the tolerance " +
                          number_text(options.target_time_tolerance) + " s; closest travel time " +
                          number_text(best.travel_time) + " s at W = " + number_text(std::exp(best.log_weight)));
  return std::move(best.result);
}

namespace {
// `value` within [low, high] (NaN is not), else InputError naming the field.
void require_within(const std::string& source, const char* field, double value, double low, double high,
                    const char* unit) {
  if (!(value >= low && value <= high))
    throw InputError(source, field, number_text(value),
                     "must be within [" + number_text(low) + ", " + number_text(high) + "] " + unit);
}
}  // namespace

void validate(const DriveSpec& spec) {
  const std::string& source = spec.plan.source;
  // 1e9 ms (11.6 days) is in effect no deadline; beyond, the clock arithmetic would overflow.
  require_within(source, "deadline_ms", spec.deadline_ms, 0.0, 1e9, "ms (0: the re-plan period)");
  if (spec.planner_cmd.empty()) return validate(spec.plan);
  if (spec.plan.request.target_time)
    throw InputError(source, "target_time", number_text(*spec.plan.request.target_time),
                     "searches calmride's planner's weight; an external planner has none");
  // The log holds a row per 10 ms: a shorter period would ask for the car's state between rows.
  require_within(source, "replan_period", spec.replan_period, 0.01, 10.0, "s");
  require_within(source, "preview_s", spec.preview_s, 1e-3, 600.0, "s");
  require_within(source, "start_timeout", spec.start_timeout_s, 1e-3, 3600.0, "s");
  if (spec.max_misses < 1)
    throw InputError(source, "max_misses", std::to_string(spec.max_misses), "must be at least 1");
}

void set_car(DriveSpec& spec, const vehicle::VehicleParams& car) {
  spec.plan.vehicle = car;
  spec.track.vehicle = car;
}

DriveResult drive(const DriveSpec& spec, const Progress& progress) {
  validate(spec);
  const DriveSetting w = setting_for(spec, route_for(spec.plan));
  DriveResult r = !spec.planner_cmd.empty()       ? drive_external(spec, w, progress)
                  : spec.plan.request.target_time ? drive_for_target_time(spec, w, progress)
                                                  : drive_receding(spec, w, progress);
  r.executed.scenario_source = recorded_source(spec.plan.scenario);
  r.tracked.report = verdict(r.executed, w.truth(), w.car, r.tracked.log);
  r.vehicle = w.car.vehicle;
  r.deadline_ms = spec.deadline_ms > 0.0
                      ? spec.deadline_ms
                      : 1000.0 * (spec.planner_cmd.empty() ? spec.plan.request.sampling_time : spec.replan_period);
  return r;
}

// Every file of the run directory in one unit: if one cannot be written, none changes.
void write_drive(const output::RunDirectory& dir, const DriveResult& r) {
  dir.write_drive({r.executed, r.tracked.log, r.tracked.report, r.vehicle, r.replans, r.plans, r.deadline_ms});
}

std::string brief_report(const DriveResult& r) {
  const nlohmann::json st = output::replan_statistics(r.replans);
  return "drive         " + std::to_string(r.replans.size()) + " re-plans, latency median " +
         fixed(st["latency_ms"]["median"].get<double>(), 2) + " ms, p99 " +
         fixed(st["latency_ms"]["p99"].get<double>(), 2) + " ms; " + std::to_string(st["deadline_misses"].get<int>()) +
         " deadline misses, " + std::to_string(st["fallbacks"].get<int>()) + " fallbacks; plan jump mean " +
         fixed(st["plan_jump"]["offset_mean_m"].get<double>(), 3) + " m, max " +
         fixed(st["plan_jump"]["offset_max_m"].get<double>(), 3) + " m\n";
}

}  // namespace calmride::app
