#pragma once
// Can a vehicle drive the plan? The planned accelerations against the
// vehicle's limits (independent of any controller), and the closed-loop run:
// tracking errors, planned vs achieved comfort, actuator saturation, friction
// use, lane departure. A verdict with its reasons.
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/world_check.hpp"
#include "calmride/tracking/closed_loop.hpp"

#include "calmride/core/fields.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace calmride::tracking {

struct FeasibilityThresholds {
  double max_lateral_error = 0.5;    // m
  double max_speed_error_rms = 1.0;  // m/s
  // Friction use, |tire force| / (mu Fz) of the worst wheel: the car as driven, and the
  // plan as the quasi-steady car (vehicle/steady_state.hpp) would carry it.
  double max_friction_use = 0.95;
  double max_saturation = 0.05;     // fraction of the run, per actuator
  double max_lane_departure = 0.0;  // s with the footprint outside the lane
  // Warn when the continuous path through the waypoints needs more lateral
  // acceleration than this times the plan's own (per-segment) peak. A curvature
  // step on the road itself (line into arc) costs the C2 path about 1.09.
  double max_path_lateral_ratio = 1.15;
  double min_ttc = 1.5;  // s: a shorter time to collision with a road user is a warning
};
template <class Self, class Visitor, core::FieldsOf<Self, FeasibilityThresholds> = 0>
void visit_fields(Self& t, Visitor&& v) {
  using core::Rule;
  v("max_lateral_error", t.max_lateral_error, Rule::non_negative);
  v("max_speed_error_rms", t.max_speed_error_rms, Rule::non_negative);
  v("max_friction_use", t.max_friction_use, Rule::non_negative);
  v("max_saturation", t.max_saturation, Rule::non_negative);
  v("max_lane_departure", t.max_lane_departure, Rule::non_negative);
  v("max_path_lateral_ratio", t.max_path_lateral_ratio, Rule::non_negative);
  v("min_ttc", t.min_ttc, Rule::non_negative);
}
// JSON with the same keys (all optional); InputError on unknown keys or bad values.
FeasibilityThresholds read_thresholds(const std::string& path);
FeasibilityThresholds thresholds_from_json(const nlohmann::json& object, const std::string& source);

struct Interval {
  double begin = 0.0, end = 0.0;  // s
};

struct PlannedLimits {
  double mu_g = 0.0;  // m/s^2
  // The friction use the plan asks of the worst wheel of the quasi-steady car, per
  // segment (its a_x, a_y at its mean speed) and on the continuous path (v^2 kappa
  // with the segment's a_x). Above 1 no car of these parameters drives the plan.
  double peak_friction_use = 0.0, path_peak_friction_use = 0.0;
  double peak_combined = 0.0;  // m/s^2, planned (horizontal, as the planner sees it)
  // m/s^2: the friction the plan asks of the tyres in the road plane, with the
  // grade's and the bank's share of gravity, scaled to a flat road's normal
  // load (|in-plane force| / normal force * g); = peak_combined on flat roads.
  double peak_road_combined = 0.0;
  double max_grade = 0.0, max_bank = 0.0;  // |dz/ds| and |bank| (rad) along the route
  double peak_lateral = 0.0;               // m/s^2, planned (per segment, v_mean^2 kappa_k)
  // m/s^2 and s: the same on the continuous (C2) path through the waypoints at the
  // planned speed. Above peak_lateral where the plan's curvature jumps between
  // stations: the discrete model spreads each heading change over one segment.
  double path_peak_lateral = 0.0, path_peak_lateral_time = 0.0;
  int over_friction = 0, over_drive = 0, over_brake = 0, over_steering = 0;  // segments
  double first_over_friction = -1.0, first_over_drive = -1.0, first_over_brake = -1.0, first_over_steering = -1.0;  // s
};

struct ComfortComparison {
  double planned = 0.0, achieved = 0.0;
};

// Predicted motion sickness incidence, planned vs achieved: after the drive and
// after the drive repeated `laps` times back to back.
struct SicknessComparison {
  planner::SicknessOptions options;
  int laps = 0;
  ComfortComparison msi_drive, msi_laps;  // %
};
SicknessComparison compare_sickness(const planner::Plan& plan, const SimLog& log,
                                    const planner::SicknessOptions& options = {}, int laps = 30);

// The world checks in a verdict (docs/VALIDATION.md): the planned states and the car as driven
// against the scenario's road users, road, goal and start.
struct WorldVerdict {
  int road_users = 0;
  scenarios::Footprint planned_box;  // the planned states' footprint
  scenarios::MotionFigures planned;
  std::optional<scenarios::MotionFigures> achieved;  // when tracked
  std::optional<scenarios::StartFigures> start;      // with a planning problem
};

struct FeasibilityReport {
  PlannedLimits planned;
  bool tracked = false;
  std::optional<Controller> controller;  // who drove, as the caller says (feasibility.json: "" when unset)
  std::optional<vehicle::Model> model;
  std::optional<ControllerStatistics> solves;  // an optimising controller's (MPC); solve times are wall clock
  std::string stop_reason;
  bool completed = false;
  double rms_lateral_error = 0, max_lateral_error = 0, rms_heading_error = 0, max_heading_error = 0;
  double rms_speed_error = 0, max_speed_error = 0;
  ComfortComparison d_ms, d_ma, msdv, peak_ax, peak_ay, peak_a, travel_time;
  std::optional<SicknessComparison> sickness;  // when asked for (compare_sickness)
  double saturation_steer = 0, saturation_steer_rate = 0, saturation_drive = 0,
         saturation_brake = 0;  // fractions of time
  // Friction use: per wheel |(F_x, F_y)| / (mu F_z) at the contact, the largest of the four
  // wheels, the same for every model; and the time with it >= 0.99 (s).
  double max_friction_use = 0, skid_time = 0;
  double peak_accel = 0;           // m/s^2, the largest achieved |(a_x, a_y)| (10 ms means)
  double peak_vertical_accel = 0;  // m/s^2, achieved |a_z| (world, gravity-free)
  double lane_departure_time = 0;  // s
  // Where the car ended against the plan's end: the distance between them (m) and its speed
  // there less the plan's (m/s, + faster).
  double end_distance = 0, end_speed_error = 0;
  std::vector<Interval> lane_departures;
  std::optional<WorldVerdict> world;  // with a scenario's world (world checks)
  bool feasible = false;
  std::vector<std::string> reasons;   // why not (empty when feasible)
  std::vector<std::string> warnings;  // what the verdict does not fail on but a reader should know
};

// `route`: its grade and bank enter the friction, drive and brake limits (null: flat).
// Segments count as over friction when their friction use exceeds `max_friction_use`.
PlannedLimits check_planned_limits(const planner::Plan& plan, const vehicle::VehicleParams& params,
                                   double max_friction_use, const scenarios::Route* route = nullptr);

// Which edges the car's footprint must keep within: the route's lane, or none here (a
// world's road is judged by judge_world instead).
enum class LaneRule { route_lane, world_road };

FeasibilityReport analyse(const planner::Plan& plan, const scenarios::Route& route,
                          const vehicle::VehicleParams& params, const SimLog& log,
                          const FeasibilityThresholds& thresholds = {}, const planner::ComfortSettings& comfort = {},
                          LaneRule lane_rule = LaneRule::route_lane);

// The motion in its world: `planned` (world times) with `planned_box`, and the log (its t = 0
// at world time `t0`) with the car's body; the figures into r.world, reasons and warnings into r.
struct WorldMotion {
  const scenarios::World* world = nullptr;
  scenarios::MotionTrack planned;
  scenarios::Footprint planned_box;
  double t0 = 0.0;  // s
};
void judge_world(FeasibilityReport& r, const WorldMotion& motion, const SimLog& log, const vehicle::VehicleParams& car,
                 const FeasibilityThresholds& thresholds);
// The car's body as a footprint about its centre of gravity.
scenarios::Footprint body_footprint(const vehicle::VehicleParams& car);

nlohmann::json to_json(const FeasibilityReport& report);

}  // namespace calmride::tracking
