#include "calmride/tracking/feasibility.hpp"
#include "world_verdict.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/interpolate.hpp"
#include "reference.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/vehicle/steady_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::tracking {
namespace {

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}
double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}
std::string hundredths(double x) { return number_text(std::round(x * 100.0) / 100.0); }
std::string at(double t) { return " (first at t = " + hundredths(t) + " s)"; }
// A quasi-steady friction use: infinite where a wheel would lift off the road.
std::string use_text(double use) {
  return std::isfinite(use) ? "up to " + hundredths(use) : "beyond any (a wheel would lift)";
}

}  // namespace

FeasibilityThresholds thresholds_from_json(const nlohmann::json& object, const std::string& source) {
  if (object.is_object() && object.contains("friction_margin"))  // files written for the earlier check
    throw InputError(
        source, "friction_margin", object["friction_margin"].dump(),
        "is no longer read: planned accelerations are judged by the quasi-steady car against max_friction_use");
  FeasibilityThresholds t;
  core::read_fields(object, source, t);
  return t;
}

FeasibilityThresholds read_thresholds(const std::string& path) {
  return thresholds_from_json(read_json_file(path), path);
}

PlannedLimits check_planned_limits(const planner::Plan& plan, const vehicle::VehicleParams& p, double max_friction_use,
                                   const scenarios::Route* route) {
  PlannedLimits out;
  out.mu_g = p.max_lateral_acceleration();
  const double max_curvature = std::tan(p.max_steer) / p.wheelbase;
  auto mark = [](int& count, double& first, double t) {
    if (count++ == 0) first = t;
  };
  // The tires carry what the actuators deliver: the road-plane demand through the
  // drive's and the steering's first-order lags (exact per segment), so a demand
  // shorter than they can follow is judged by what of it reaches the road.
  double along_lag = 0.0, across_lag = 0.0;
  for (std::size_t k = 0; k + 1 < plan.rows.size(); ++k) {
    const planner::PlanRow& r = plan.rows[k];
    const double v = 0.5 * (r.v + plan.rows[k + 1].v), dt = plan.rows[k + 1].t - r.t;
    const double combined = std::hypot(r.ax, r.ay);
    out.peak_combined = std::max(out.peak_combined, combined);
    out.peak_lateral = std::max(out.peak_lateral, std::abs(r.ay));
    // Gravity's share along the slope (sin grade) and across the bank (sin bank, + left side up), and the normal load.
    scenarios::Route::SurfacePoint surface;
    if (route)
      surface = route->surface_at(0.5 * (r.s + plan.rows[k + 1].s), 0.5 * (r.offset + plan.rows[k + 1].offset));
    const double grade = std::atan(surface.grade), g = core::kGravity;
    const double along = r.ax + g * std::sin(grade),
                 across = r.ay * std::cos(surface.bank) + g * std::sin(surface.bank);
    const double normal = g * std::cos(grade) * std::cos(surface.bank) - r.ay * std::sin(surface.bank);
    const double road_combined =
        normal > 0.0 ? std::hypot(along, across) * g / normal : std::numeric_limits<double>::infinity();
    out.peak_road_combined = std::max(out.peak_road_combined, road_combined);
    out.max_grade = std::max(out.max_grade, std::abs(surface.grade));
    out.max_bank = std::max(out.max_bank, std::abs(surface.bank));
    double use = std::numeric_limits<double>::infinity();  // the road lifts the car off: no normal load
    if (normal > 0.0) {
      const double to_flat = g / normal;  // the normal load's scale
      if (k == 0) along_lag = along * to_flat, across_lag = across * to_flat;
      along_lag += (along * to_flat - along_lag) * (1.0 - std::exp(-dt / p.drive_time_constant));
      across_lag += (across * to_flat - across_lag) * (1.0 - std::exp(-dt / p.steer_time_constant));
      use = vehicle::steady_demand(p, along_lag, across_lag, v).friction_use;
    }
    out.peak_friction_use = std::max(out.peak_friction_use, use);
    if (use > max_friction_use) mark(out.over_friction, out.first_over_friction, r.t);
    if (along > (p.drive_force_limit(v) - p.resistance(v)) / p.mass) mark(out.over_drive, out.first_over_drive, r.t);
    if (along < -(p.max_brake_force + p.resistance(v)) / p.mass) mark(out.over_brake, out.first_over_brake, r.t);
    if (std::abs(r.curvature) > max_curvature) mark(out.over_steering, out.first_over_steering, r.t);
  }
  const internal::Reference reference(plan);
  double where = 0.0;
  out.path_peak_lateral = reference.peak_lateral_acceleration(&where);
  const core::Bracket b = core::bracket(reference.waypoint_arc_lengths(), where);  // time by the waypoint before
  out.path_peak_lateral_time = plan.rows[b.lower].t;
  const std::vector<double>& at_waypoint = reference.waypoint_arc_lengths();
  for (const double s : reference.path().arc_lengths()) {
    const double v = reference.planned_speed_at(s), ay = v * v * reference.path().curvature_at(s);
    const double ax = plan.rows[std::min(core::bracket(at_waypoint, s).lower, plan.rows.size() - 2)].ax;
    out.path_peak_friction_use =
        std::max(out.path_peak_friction_use, vehicle::steady_demand(p, ax, ay, v).friction_use);
  }
  return out;
}

namespace {

// The planned limits' reasons and warnings (independent of the closed loop).
void judge_planned(FeasibilityReport& r, const FeasibilityThresholds& th) {
  const bool sloped = r.planned.max_grade > 0.0 || r.planned.max_bank > 0.0;
  if (r.planned.over_friction)
    r.reasons.push_back("planned accelerations ask the worst wheel for friction use " +
                        use_text(r.planned.peak_friction_use) + " (limit " + number_text(th.max_friction_use) +
                        "; quasi-steady car) on " + std::to_string(r.planned.over_friction) + " segments" +
                        at(r.planned.first_over_friction) + "; peak " + number_text(r.planned.peak_road_combined) +
                        " m/s^2" + (sloped ? " in the road plane (grade and bank included)" : ""));
  if (r.planned.over_drive)
    r.reasons.push_back("planned acceleration exceeds the drive force/power limit on " +
                        std::to_string(r.planned.over_drive) + " segments" + at(r.planned.first_over_drive));
  if (r.planned.over_brake)
    r.reasons.push_back("planned deceleration exceeds the brake limit on " + std::to_string(r.planned.over_brake) +
                        " segments" + at(r.planned.first_over_brake));
  const std::string path_needs =
      "the continuous path through the waypoints needs " + hundredths(r.planned.path_peak_lateral) +
      " m/s^2 lateral at the planned speed (t = " + hundredths(r.planned.path_peak_lateral_time) + " s)";
  // The tracker drives that path, so the closed loop judges it; one warning says why it may fail.
  std::vector<std::string> findings;
  if (r.planned.path_peak_lateral > th.max_path_lateral_ratio * r.planned.peak_lateral &&
      r.planned.path_peak_lateral > r.planned.peak_lateral + 0.1)  // not on near-straight roads, m/s^2
    findings.push_back(hundredths(r.planned.path_peak_lateral / r.planned.peak_lateral) +
                       " x the plan's per-segment peak " + hundredths(r.planned.peak_lateral) +
                       " m/s^2: its curvature jumps between stations");
  if (r.planned.path_peak_friction_use > th.max_friction_use)
    findings.push_back("friction use " + use_text(r.planned.path_peak_friction_use) + " (limit " +
                       number_text(th.max_friction_use) + "; quasi-steady car)");
  if (!findings.empty())
    r.warnings.push_back(path_needs + ", " + findings.front() + (findings.size() > 1 ? "; " + findings.back() : ""));
  if (r.planned.over_steering)
    r.reasons.push_back("planned curvature exceeds the steering limit on " + std::to_string(r.planned.over_steering) +
                        " segments" + at(r.planned.first_over_steering));
}

}  // namespace

namespace {

// Whether any corner of the body lies outside the lane's edges (projected on the
// centre line from the last match, `hint`).
bool footprint_outside(const LogRow& row, const vehicle::VehicleParams& p, const scenarios::Route& route,
                       const scenarios::Polyline& lane, std::size_t& hint) {
  const double body_front = (p.cog_to_front - p.cog_to_rear()) / 2.0 + p.body_length / 2.0,
               body_rear = (p.cog_to_front - p.cog_to_rear()) / 2.0 - p.body_length / 2.0;
  const Eigen::Vector2d fwd(std::cos(row.heading), std::sin(row.heading)), left(-fwd.y(), fwd.x());
  const Eigen::Vector2d cog(row.x, row.y);
  hint = lane.errors_near(cog, row.heading, hint, 10, 40).segment;
  for (double along : {body_front, body_rear})
    for (double side : {p.body_width / 2.0, -p.body_width / 2.0}) {
      const scenarios::PathErrors e = lane.errors_near(cog + along * fwd + side * left, row.heading, hint, 10, 40);
      if (std::abs(e.lateral) >
          route.lane_width_at(e.along) / 2.0 + route.widening_at(e.along, e.lateral > 0 ? 1.0 : -1.0))
        return true;
    }
  return false;
}

// The closed loop's figures from its log: errors, peaks, saturation, skid and lane departures.
void measure_log(FeasibilityReport& r, const scenarios::Route& route, const vehicle::VehicleParams& p,
                 const SimLog& log) {
  std::vector<double> lat, head, speed;
  const double steer_rate_limit = 0.98 * p.max_steer_rate;
  const scenarios::Polyline lane = scenarios::centre_line(route);
  std::size_t hint = 0;
  double sat_steer = 0, sat_rate = 0, sat_drive = 0, sat_brake = 0, total = 0;
  bool departed = false;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const LogRow& row = log.rows[k];
    lat.push_back(row.lat_error);
    head.push_back(row.heading_error);
    speed.push_back(row.speed_error);
    r.max_friction_use = std::max(r.max_friction_use, row.friction_use);
    r.peak_accel = std::max(r.peak_accel, std::hypot(row.ax, row.ay));
    r.peak_vertical_accel = std::max(r.peak_vertical_accel, std::abs(row.az));
    if (k == 0) continue;
    const double dt = row.t - log.rows[k - 1].t;
    total += dt;
    if (row.friction_use >= 0.99) r.skid_time += dt;
    if (std::abs(row.steer) >= p.max_steer - 1e-3) sat_steer += dt;
    if (std::abs(row.steer - log.rows[k - 1].steer) / dt >= steer_rate_limit) sat_rate += dt;
    if (row.drive_command > p.drive_force_limit(std::abs(row.v)) * (1.0 + 1e-9)) sat_drive += dt;
    if (row.brake_command > p.max_brake_force) sat_brake += dt;
    const bool outside = footprint_outside(row, p, route, lane, hint);
    if (outside) {
      r.lane_departure_time += dt;
      if (!departed) r.lane_departures.push_back({log.rows[k - 1].t, row.t});
      r.lane_departures.back().end = row.t;
    }
    departed = outside;
  }
  r.rms_lateral_error = rms(lat), r.max_lateral_error = max_abs(lat);
  r.rms_heading_error = rms(head), r.max_heading_error = max_abs(head);
  r.rms_speed_error = rms(speed), r.max_speed_error = max_abs(speed);
  if (total > 0.0) {
    r.saturation_steer = sat_steer / total, r.saturation_steer_rate = sat_rate / total;
    r.saturation_drive = sat_drive / total, r.saturation_brake = sat_brake / total;
  }
}

// The car must end where its plan ends, as fast: reaching the end faster than planned (by
// kEndSpeedMargin, or a tenth of the planned speed when more; through a stop when the plan ends
// at kStopSpeed or slower), or never reaching it (the run timed out kEndGap short of it), is the
// plan not driven.
constexpr double kStopSpeed = 2.0, kEndSpeedMargin = 1.0, kEndGap = 1.0;  // m/s, m/s, m
void judge_end(FeasibilityReport& r, const planner::Plan& plan, const SimLog& log) {
  if (log.rows.empty() || plan.rows.empty() || log.stop_reason == StopReason::read_from_file) return;
  const planner::PlanRow& end = plan.rows.back();
  const LogRow& last = log.rows.back();
  r.end_distance = std::hypot(last.x - end.x, last.y - end.y), r.end_speed_error = last.v - end.v;
  if (!log.completed()) return;  // stopped early: said already
  if (r.end_speed_error > std::max(kEndSpeedMargin, 0.1 * end.v))
    r.reasons.push_back(
        std::string(end.v <= kStopSpeed ? "the car runs through its plan's stop" : "the car reaches its plan's end") +
        " at " + hundredths(last.v) + " m/s (planned " + hundredths(end.v) + " m/s)");
  const Eigen::Vector2d to_end(end.x - last.x, end.y - last.y), forward(std::cos(last.heading), std::sin(last.heading));
  if (r.end_distance > kEndGap && to_end.dot(forward) > 0.0)
    r.reasons.push_back("the car ends " + hundredths(r.end_distance) + " m short of its plan's end at " +
                        hundredths(last.v) + " m/s (the run timed out)");
}

// The closed loop's reasons and warnings against the thresholds.
void judge_closed_loop(FeasibilityReport& r, const FeasibilityThresholds& th, LaneRule lane_rule) {
  const bool sloped = r.planned.max_grade > 0.0 || r.planned.max_bank > 0.0;
  if (r.max_lateral_error > th.max_lateral_error)
    r.reasons.push_back("max lateral error " + number_text(r.max_lateral_error) + " m exceeds " +
                        number_text(th.max_lateral_error) + " m");
  if (r.rms_speed_error > th.max_speed_error_rms)
    r.reasons.push_back("RMS speed error " + number_text(r.rms_speed_error) + " m/s exceeds " +
                        number_text(th.max_speed_error_rms) + " m/s");
  // More than friction allows is an artefact of the model, not a property of the plan: say so.
  if (!sloped && r.peak_accel > 1.02 * r.planned.mu_g)
    r.warnings.push_back("the car's achieved acceleration reached " + hundredths(r.peak_accel / r.planned.mu_g) +
                         " mu g (10 ms mean): more than friction allows on a flat road, the vehicle model's transient");
  if (r.max_friction_use > th.max_friction_use)
    r.reasons.push_back("friction use reached " + number_text(r.max_friction_use) + " (limit " +
                        number_text(th.max_friction_use) + ")");
  const std::pair<const char*, double> saturations[] = {{"steering angle", r.saturation_steer},
                                                        {"steering rate", r.saturation_steer_rate},
                                                        {"drive force", r.saturation_drive},
                                                        {"brake force", r.saturation_brake}};
  for (const auto& [name, fraction] : saturations)
    if (fraction > th.max_saturation)
      r.reasons.push_back(std::string(name) + " saturated " + number_text(std::round(fraction * 1000.0) / 10.0) +
                          "% of the time");
  if (r.solves && r.solves->solves > 0 && 2 * r.solves->fallbacks > r.solves->solves)  // the controller, not the plan
    r.reasons.push_back("the controller's solves failed " + std::to_string(r.solves->fallbacks) + " of " +
                        std::to_string(r.solves->solves) + " times (it drove on earlier solutions): check its gains");
  if (lane_rule == LaneRule::route_lane && r.lane_departure_time > th.max_lane_departure)
    r.reasons.push_back("the footprint left the lane for " + number_text(r.lane_departure_time) + " s" +
                        at(r.lane_departures.empty() ? 0.0 : r.lane_departures.front().begin));
}

}  // namespace

FeasibilityReport analyse(const planner::Plan& plan, const scenarios::Route& route, const vehicle::VehicleParams& p,
                          const SimLog& log, const FeasibilityThresholds& th, const planner::ComfortSettings& comfort,
                          LaneRule lane_rule) {
  FeasibilityReport r;
  r.planned = check_planned_limits(plan, p, th.max_friction_use, &route);
  judge_planned(r, th);
  r.tracked = !log.rows.empty();
  r.completed = log.completed();
  r.stop_reason = log.stop_text();
  r.solves = log.controller;
  if (!log.completed())
    r.reasons.push_back("the closed-loop run stopped early at t = " + number_text(log.stop_time) +
                        " s: " + log.stop_text());
  measure_log(r, route, p, log);
  const planner::ComfortMetrics a = planner::evaluate_comfort(achieved_series(log), comfort);
  const planner::ComfortMetrics& m = plan.metrics;
  r.d_ms = {m.d_ms, a.d_ms}, r.d_ma = {m.d_ma, a.d_ma}, r.msdv = {m.msdv, a.msdv};
  r.peak_ax = {m.peak_ax, a.peak_ax}, r.peak_ay = {m.peak_ay, a.peak_ay}, r.peak_a = {m.peak_a, a.peak_a};
  r.travel_time = {m.travel_time, log.rows.empty() ? 0.0 : log.rows.back().t};
  judge_end(r, plan, log);
  judge_closed_loop(r, th, lane_rule);
  r.feasible = r.reasons.empty();
  return r;
}

SicknessComparison compare_sickness(const planner::Plan& plan, const SimLog& log,
                                    const planner::SicknessOptions& options, int laps) {
  SicknessComparison c;
  c.options = options, c.laps = laps;
  const planner::VehicleMotion planned = planner::planned_motion(plan), achieved = achieved_motion(log);
  auto msi = [&](const planner::VehicleMotion& m, int n) {
    return m.t.size() < 2 ? 0.0 : planner::final_msi(m, options, n);
  };
  c.msi_drive = {msi(planned, 1), msi(achieved, 1)};
  c.msi_laps = {msi(planned, laps), msi(achieved, laps)};
  return c;
}

namespace {

nlohmann::json pair_json(const ComfortComparison& c) { return {{"planned", c.planned}, {"achieved", c.achieved}}; }

nlohmann::json planned_limits_json(const PlannedLimits& p) {
  return {{"mu_g", p.mu_g},
          {"peak_friction_use", p.peak_friction_use},
          {"path_peak_friction_use", p.path_peak_friction_use},
          {"peak_combined_accel", p.peak_combined},
          {"peak_road_plane_accel", p.peak_road_combined},
          {"max_grade", p.max_grade},
          {"max_bank_rad", p.max_bank},
          {"peak_lateral_accel", p.peak_lateral},
          {"path_peak_lateral_accel", p.path_peak_lateral},
          {"path_peak_lateral_accel_time_s", p.path_peak_lateral_time},
          {"segments_over_friction", p.over_friction},
          {"segments_over_drive_limit", p.over_drive},
          {"segments_over_brake_limit", p.over_brake},
          {"segments_over_steering_limit", p.over_steering}};
}

nlohmann::json controller_solves_json(const ControllerStatistics& c) {
  nlohmann::json out = {{"solves", c.solves},
                        {"fallbacks", c.fallbacks},
                        {"iterations_mean", c.iterations_mean},
                        {"iterations_max", c.iterations_max},
                        {"solve_ms_median", c.solve_ms_median},
                        {"solve_ms_p99", c.solve_ms_p99},
                        {"solve_ms_max", c.solve_ms_max}};
  if (c.fallbacks > 0) {  // why the solves that fell back stopped
    nlohmann::json by_status = nlohmann::json::object();
    for (const auto& [name, status] : core::method_status_names)
      if (const int n = c.fallbacks_by_status[static_cast<std::size_t>(status)]) by_status[name] = n;
    out["fallbacks_by_status"] = by_status;
  }
  return out;
}

nlohmann::json closed_loop_json(const FeasibilityReport& r) {
  nlohmann::json departures = nlohmann::json::array();
  for (const Interval& i : r.lane_departures) departures.push_back({{"begin_s", i.begin}, {"end_s", i.end}});
  nlohmann::json out = {
      {"controller", r.controller ? to_string(*r.controller) : ""},
      {"model", r.model ? vehicle::to_string(*r.model) : ""},
      {"completed", r.completed},
      {"stop_reason", r.stop_reason},
      {"rms_lateral_error", r.rms_lateral_error},
      {"max_lateral_error", r.max_lateral_error},
      {"rms_heading_error", r.rms_heading_error},
      {"max_heading_error", r.max_heading_error},
      {"rms_speed_error", r.rms_speed_error},
      {"max_speed_error", r.max_speed_error},
      {"saturation_fraction",
       {{"steer", r.saturation_steer},
        {"steer_rate", r.saturation_steer_rate},
        {"drive", r.saturation_drive},
        {"brake", r.saturation_brake}}},
      {"friction_use_measure", "per wheel |(F_x, F_y)| / (mu F_z) at the contact, the largest of the four wheels"},
      {"max_friction_use", r.max_friction_use},
      {"peak_accel", r.peak_accel},
      {"skid_time_s", r.skid_time},
      {"peak_vertical_accel", r.peak_vertical_accel},
      {"lane_departure_time_s", r.lane_departure_time},
      {"end_distance_m", r.end_distance},
      {"end_speed_error_mps", r.end_speed_error},
      {"lane_departures", departures}};
  if (r.solves) out["controller_solves"] = controller_solves_json(*r.solves);
  return out;
}

nlohmann::json comfort_json(const FeasibilityReport& r) {
  return {{"d_ms", pair_json(r.d_ms)},
          {"d_ma", pair_json(r.d_ma)},
          {"msdv", pair_json(r.msdv)},
          {"peak_ax", pair_json(r.peak_ax)},
          {"peak_ay", pair_json(r.peak_ay)},
          {"peak_a", pair_json(r.peak_a)},
          {"travel_time_s", pair_json(r.travel_time)}};
}

nlohmann::json sickness_json(const SicknessComparison& s) {
  return {{"model", planner::to_string(s.options.model)},
          {"seat_m", {s.options.seat.x(), s.options.seat.y(), s.options.seat.z()}},
          {"laps", s.laps},
          {"msi_drive_pct", pair_json(s.msi_drive)},
          {"msi_laps_pct", pair_json(s.msi_laps)}};
}

}  // namespace

nlohmann::json to_json(const FeasibilityReport& r) {
  nlohmann::json out = {{"verdict", r.feasible ? "feasible" : "infeasible"},
                        {"reasons", r.reasons},
                        {"warnings", r.warnings},
                        {"planned_limits", planned_limits_json(r.planned)},
                        {"closed_loop", closed_loop_json(r)},
                        {"comfort", comfort_json(r)}};
  if (r.world) add_world(out, *r.world);
  if (r.sickness) out["sickness"] = sickness_json(*r.sickness);
  return out;
}

}  // namespace calmride::tracking
