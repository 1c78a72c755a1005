#pragma once
// Vehicle parameters (SI units). Defaults resemble the paper's test car, a
// compact SUV (Hyundai Tucson hybrid: ~1.65 t, wheelbase ~2.68 m).
#include "calmride/core/fields.hpp"
#include "calmride/core/vehicle_body.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace calmride::vehicle {

struct VehicleParams {
  double mass = 1650.0;                             // kg
  double yaw_inertia = 2900.0;                      // kg m^2
  double cog_height = 0.60;                         // m above ground
  double wheelbase = 2.68;                          // m
  double cog_to_front = 1.20;                       // m, CoG to front axle
  double track_width = 1.62;                        // m
  double body_width = core::VehicleBody{}.width;    // m
  double body_length = core::VehicleBody{}.length;  // m, centred between the axles
  double wheel_radius = 0.35;                       // m
  double max_steer = 0.61;                          // rad at the road wheels (~35 deg)
  double max_steer_rate = 0.70;                     // rad/s at the road wheels
  // Steering geometry: 1 turns both front wheels about one point on the rear
  // axle's line (Ackermann), 0 steers them in parallel. max_steer and the
  // actuators act on the single-track angle between them.
  double ackermann = 0.5;
  double max_drive_force = 6500.0;   // N at the wheels
  double max_drive_power = 120e3;    // W at the wheels
  double max_brake_force = 16000.0;  // N, total
  double friction = 0.9;             // tire-road friction coefficient mu
  // Suspension, per wheel (Bullet's raycast suspension; its default force cap of
  // 6000 N is too low for this mass).
  double suspension_stiffness = 35000.0;  // N/m
  double suspension_damping = 2500.0;     // N s/m
  double suspension_rest_length = 0.35;   // m
  double suspension_travel = 0.20;        // m, either way from rest
  double max_suspension_force = 20000.0;  // N
  // Beyond full compression (rest length - travel) a bump stop carries the load:
  // without it Bullet's spring tops out at stiffness x travel = 7 kN and the car
  // rolls over on its outer wheels near 1 g.
  double bump_stop_stiffness = 350000.0;  // N/m
  // Anti-roll bars, per axle: the load (N) moved from the less to the more
  // compressed wheel per metre of difference in their compressions. With the
  // springs, 0.38 deg of roll per m/s^2 (a compact SUV: 3.5-4.5 deg/g).
  double anti_roll_stiffness_front = 13000.0;  // N/m
  double anti_roll_stiffness_rear = 9000.0;    // N/m
  // Tire model only: cornering stiffness per tire at its static load, N/rad
  // (it scales with the load: a constant cornering coefficient).
  double cornering_stiffness_front = 75000.0;
  double cornering_stiffness_rear = 90000.0;
  // Actuators: first-order lag and dead time (Autoware simple planning simulator style).
  double steer_time_constant = 0.08;  // s
  double steer_dead_time = 0.0;       // s
  double drive_time_constant = 0.12;  // s, drive and brake force
  double drive_dead_time = 0.0;       // s
  // Resistances.
  double rolling_resistance = 0.012;  // coefficient
  double drag_area = 0.85;            // m^2, Cd * A
  double air_density = 1.2;           // kg/m^3
  double front_brake_share = 0.6;     // of the total brake force, without brake_force_distribution
  // ABS: a braked wheel is held at its slip target (the peak of the mu-slip curve):
  // its brake never takes more than the friction circle leaves beside its cornering
  // force, so it never locks. Off: a wheel braked beyond its grip locks and slides.
  bool anti_lock_brakes = true;
  // EBD: the brake force shared by the wheels' friction capacity mu Fz (the ideal
  // distribution, per wheel as cornering brake control does) instead of front_brake_share.
  bool brake_force_distribution = true;

  double max_lateral_acceleration() const;  // mu * g, m/s^2
  // Static stability factor t / (2 h): the lateral acceleration, in g, at which a
  // rigid car of this track and CoG height tips over on a flat road.
  double static_stability_factor() const { return track_width / (2.0 * cog_height); }
  // Largest drive force available at speed v (force and power limits), N.
  double drive_force_limit(double v) const;
  double cog_to_rear() const { return wheelbase - cog_to_front; }
  // Rolling resistance plus aerodynamic drag at speed v, N (positive opposes motion).
  double resistance(double v) const;
  // Linear understeer gradient of the tire model, rad per m/s^2:
  // delta = wheelbase / R + K a_y in steady cornering.
  double understeer_gradient() const;
};

// The one list of VehicleParams fields (core/fields.hpp): JSON keys and rules.
template <class Self, class Visitor, core::FieldsOf<Self, VehicleParams> = 0>
void visit_fields(Self& p, Visitor&& v) {
  using core::Rule;
  v("mass", p.mass, Rule::positive);
  v("yaw_inertia", p.yaw_inertia, Rule::positive);
  v("cog_height", p.cog_height, Rule::positive);
  v("wheelbase", p.wheelbase, Rule::positive);
  v("cog_to_front", p.cog_to_front, Rule::positive);
  v("track_width", p.track_width, Rule::positive);
  v("body_width", p.body_width, Rule::positive);
  v("body_length", p.body_length, Rule::positive);
  v("wheel_radius", p.wheel_radius, Rule::positive);
  v("max_steer", p.max_steer, Rule::positive);
  v("max_steer_rate", p.max_steer_rate, Rule::positive);
  v("ackermann", p.ackermann, Rule::non_negative);
  v("max_drive_force", p.max_drive_force, Rule::positive);
  v("max_drive_power", p.max_drive_power, Rule::positive);
  v("max_brake_force", p.max_brake_force, Rule::positive);
  v("friction", p.friction, Rule::positive);
  v("suspension_stiffness", p.suspension_stiffness, Rule::positive);
  v("suspension_damping", p.suspension_damping, Rule::positive);
  v("suspension_rest_length", p.suspension_rest_length, Rule::positive);
  v("suspension_travel", p.suspension_travel, Rule::positive);
  v("max_suspension_force", p.max_suspension_force, Rule::positive);
  v("bump_stop_stiffness", p.bump_stop_stiffness, Rule::positive);
  v("cornering_stiffness_front", p.cornering_stiffness_front, Rule::positive);
  v("cornering_stiffness_rear", p.cornering_stiffness_rear, Rule::positive);
  v("steer_time_constant", p.steer_time_constant, Rule::positive);
  v("steer_dead_time", p.steer_dead_time, Rule::non_negative);
  v("drive_time_constant", p.drive_time_constant, Rule::positive);
  v("drive_dead_time", p.drive_dead_time, Rule::non_negative);
  v("rolling_resistance", p.rolling_resistance, Rule::non_negative);
  v("drag_area", p.drag_area, Rule::non_negative);
  v("air_density", p.air_density, Rule::non_negative);
  v("front_brake_share", p.front_brake_share, Rule::non_negative);
  v("anti_roll_stiffness_front", p.anti_roll_stiffness_front, Rule::non_negative);
  v("anti_roll_stiffness_rear", p.anti_roll_stiffness_rear, Rule::non_negative);
  v("anti_lock_brakes", p.anti_lock_brakes);
  v("brake_force_distribution", p.brake_force_distribution);
}

// Throws calmride::InputError naming `source`, the field and the value.
void validate(const VehicleParams& params, const std::string& source);
// Reads a JSON object of VehicleParams fields onto the defaults (unknown keys are errors).
VehicleParams vehicle_params_from_json(const nlohmann::json& object, const std::string& source);
VehicleParams read_vehicle_params(const std::string& path);
// Every field, readable by vehicle_params_from_json.
nlohmann::json to_json(const VehicleParams& params);

}  // namespace calmride::vehicle
