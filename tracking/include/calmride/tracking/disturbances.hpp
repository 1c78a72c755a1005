#pragma once
// What the planner in the loop does not know, or not in time (calmride drive):
// errors of the state estimate it re-plans from, the road's grip and wind, the
// car's actuator delays, and speed limits it learns of only when they come into
// view. A JSON object (a --disturbances file, or a scenario's "disturbances"
// block) with these keys, all optional, none active by default (docs/TRACKING.md).
#include "calmride/core/fields.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/vehicle/vehicle_params.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace calmride::tracking {

struct EstimationErrors {
  // Standard deviations of white Gaussian noise on each estimate (seeded).
  double position_noise = 0.0;  // m, each of world x and y
  double heading_noise = 0.0;   // rad
  double speed_noise = 0.0;     // m/s
  double accel_noise = 0.0;     // m/s^2, each 100 Hz sample of a_x and a_y (averaged over the step)
  // Constant offsets.
  double position_bias_x = 0.0, position_bias_y = 0.0;  // m, world
  double heading_bias = 0.0;                            // rad
  double speed_bias = 0.0;                              // m/s
  double accel_bias = 0.0;                              // m/s^2, on a_x and a_y
  double latency = 0.0;  // s: the estimate describes the car this long before the re-plan
};
template <class Self, class Visitor, core::FieldsOf<Self, EstimationErrors> = 0>
void visit_fields(Self& e, Visitor&& v) {
  using core::Rule;
  v("estimation.position_noise", e.position_noise, Rule::non_negative);
  v("estimation.heading_noise", e.heading_noise, Rule::non_negative);
  v("estimation.speed_noise", e.speed_noise, Rule::non_negative);
  v("estimation.accel_noise", e.accel_noise, Rule::non_negative);
  v("estimation.position_bias_x", e.position_bias_x, Rule::finite);
  v("estimation.position_bias_y", e.position_bias_y, Rule::finite);
  v("estimation.heading_bias", e.heading_bias, Rule::finite);
  v("estimation.speed_bias", e.speed_bias, Rule::finite);
  v("estimation.accel_bias", e.accel_bias, Rule::finite);
  v("estimation.latency", e.latency, Rule::non_negative);
}

// A stretch of road with other grip (wet, icy): mu under every wheel whose axle is in [s_start, s_end].
struct FrictionPatch {
  double s_start = 0.0, s_end = 0.0;  // m, route stations
  double friction = 0.9;              // -, replaces the car's friction coefficient there
};

// A lateral wind gust: a force on the car's centre of mass across its heading
// (N, + pushes it to its left), rising and falling as 1 - cos over the gust:
// over [t_start, t_start + duration] (s), or while the car is within [s_start, s_end] (m).
struct WindGust {
  double force = 0.0;  // N, peak
  std::optional<double> t_start, duration;
  std::optional<double> s_start, s_end;
};

// A speed limit that applies over [s_start, s_end] from the start, but that the
// planner only learns of once the car is within `revealed_m` of s_start, or,
// without it, once s_start comes into the planner's preview (a sign coming
// into view, the paper's unforeseeable changes).
struct SpeedLimitChange {
  double s_start = 0.0, s_end = 0.0;  // m
  double v_max = 0.0;                 // m/s
  std::optional<double> revealed_m;   // m before s_start; none: the preview's length
};

struct Disturbances {
  EstimationErrors estimation;
  std::vector<FrictionPatch> friction_patches;
  std::vector<WindGust> wind_gusts;
  std::optional<double> steer_dead_time, drive_dead_time;  // s: override the car's (actuators.*)
  std::vector<SpeedLimitChange> speed_limits;
  bool affects_road() const { return !friction_patches.empty() || !wind_gusts.empty(); }
};

// InputError naming the file, field and value (unknown keys too). Stations are
// checked against the route when the drive starts (check_on_route).
Disturbances read_disturbances(const std::string& path);
Disturbances disturbances_from_json(const nlohmann::json& document, const std::string& source);
void check_on_route(const Disturbances& d, const scenarios::Route& route, const std::string& source);
// The car with the actuator overrides applied.
vehicle::VehicleParams with_actuators(const vehicle::VehicleParams& car, const Disturbances& d);
// The route as it is (every speed-limit change applied), and as the planner
// knows it with the first `revealed` changes (in order of s_start) applied.
scenarios::Route route_with_limits(const scenarios::Route& route, const std::vector<SpeedLimitChange>& changes,
                                   std::size_t revealed);

// The road conditions along a route for one closed loop (it keeps projection
// hints along the drive, so each loop has its own copy): grip per axle and the gust force.
class RoadConditions {
 public:
  RoadConditions(const scenarios::Route& route, const Disturbances& d, double friction);
  // mu under the four wheels (front left, front right, rear left, rear right) of a
  // car whose axles are at these positions (world, m).
  std::array<double, 4> friction(const Eigen::Vector2d& front_axle, const Eigen::Vector2d& rear_axle);
  // The wind force (N, world) on a car at time t (s), position and heading.
  Eigen::Vector3d wind(double t, const Eigen::Vector2d& position, double heading);

 private:
  double station_of(const Eigen::Vector2d& p, std::size_t& hint) const;
  bool none() const { return patches_.empty() && gusts_.empty(); }
  scenarios::Polyline lane_;
  std::vector<FrictionPatch> patches_;
  std::vector<WindGust> gusts_;
  double friction_;
  std::size_t hint_front_ = 0, hint_rear_ = 0, hint_wind_ = 0;  // projection hints along the drive
};

}  // namespace calmride::tracking
