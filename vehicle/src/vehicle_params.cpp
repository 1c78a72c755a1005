#include "calmride/vehicle/vehicle_params.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

namespace calmride::vehicle {
namespace {
using core::kGravity;

}  // namespace

double VehicleParams::max_lateral_acceleration() const { return friction * kGravity; }

double VehicleParams::resistance(double v) const {
  // tanh makes rolling resistance vanish smoothly at rest (no creep, no chatter).
  return rolling_resistance * mass * kGravity * std::tanh(v / 0.1) + 0.5 * air_density * drag_area * v * std::abs(v);
}

double VehicleParams::understeer_gradient() const {
  const double front_axle_mass = mass * cog_to_rear() / wheelbase, rear_axle_mass = mass * cog_to_front / wheelbase;
  return front_axle_mass / (2.0 * cornering_stiffness_front) - rear_axle_mass / (2.0 * cornering_stiffness_rear);
}

double VehicleParams::drive_force_limit(double v) const {
  return v > 0.0 ? std::min(max_drive_force, max_drive_power / v) : max_drive_force;
}

void validate(const VehicleParams& p, const std::string& source) {
  core::validate_fields(p, source);
  // Plausible ranges for a road vehicle: finite but absurd values (a mass of 1e-300 kg)
  // make the physics produce NaN instead of an error.
  const std::tuple<const char*, double, double, double> ranges[] = {
      {"mass", p.mass, 100.0, 100000.0},
      {"yaw_inertia", p.yaw_inertia, 10.0, 1e7},
      {"cog_height", p.cog_height, 0.1, 5.0},
      {"wheelbase", p.wheelbase, 0.5, 20.0},
      {"track_width", p.track_width, 0.5, 5.0},
      {"wheel_radius", p.wheel_radius, 0.1, 2.0},
      {"max_drive_force", p.max_drive_force, 1.0, 1e6},
      {"max_brake_force", p.max_brake_force, 1.0, 1e6},
      {"suspension_stiffness", p.suspension_stiffness, 1e3, 1e7},
      {"bump_stop_stiffness", p.bump_stop_stiffness, 1e3, 1e9}};
  for (const auto& [name, value, low, high] : ranges)
    if (value < low || value > high)
      throw InputError(source, name, number_text(value),
                       "outside the plausible range [" + number_text(low) + ", " + number_text(high) + "]");
  if (p.ackermann > 1.0) throw InputError(source, "ackermann", number_text(p.ackermann), "must be within [0, 1]");
  if (p.front_brake_share > 1.0)
    throw InputError(source, "front_brake_share", number_text(p.front_brake_share), "must be within [0, 1]");
  const double static_load = p.mass * kGravity / 4.0;
  if (static_load / p.suspension_stiffness >= p.suspension_travel)
    throw InputError(source, "suspension_stiffness", number_text(p.suspension_stiffness),
                     "static deflection " + number_text(static_load / p.suspension_stiffness) +
                         " m exceeds suspension_travel = " + number_text(p.suspension_travel) + " m");
  if (p.max_suspension_force < 2.0 * static_load)
    throw InputError(source, "max_suspension_force", number_text(p.max_suspension_force),
                     "must be at least twice the static wheel load (" + number_text(2.0 * static_load) + " N)");
  if (p.cog_to_front >= p.wheelbase)
    throw InputError(source, "cog_to_front", number_text(p.cog_to_front),
                     "must be less than wheelbase = " + number_text(p.wheelbase));
  if (p.body_length <= p.wheelbase)
    throw InputError(source, "body_length", number_text(p.body_length),
                     "must exceed wheelbase = " + number_text(p.wheelbase));
  if (p.track_width > p.body_width)
    throw InputError(source, "track_width", number_text(p.track_width),
                     "must not exceed body_width = " + number_text(p.body_width));
  if (p.max_steer >= 1.5) throw InputError(source, "max_steer", number_text(p.max_steer), "must be below 1.5 rad");
  if (p.friction > 2.0) throw InputError(source, "friction", number_text(p.friction), "must be at most 2");
  // The tires must slide before the car tips: mu below t / (2 h), with 10% kept for
  // body roll (which moves the centre of mass outwards).
  if (p.friction > 0.9 * p.static_stability_factor())
    throw InputError(source, "friction", number_text(p.friction),
                     "the car would tip over before its tires slide: needs mu <= 0.9 t / (2 h) = " +
                         number_text(0.9 * p.static_stability_factor()) + " (track_width " +
                         number_text(p.track_width) + " m, cog_height " + number_text(p.cog_height) + " m)");
}

VehicleParams vehicle_params_from_json(const nlohmann::json& object, const std::string& source) {
  VehicleParams p;
  core::read_fields(object, source, p);
  validate(p, source);
  return p;
}

nlohmann::json to_json(const VehicleParams& p) { return core::fields_json(p); }

VehicleParams read_vehicle_params(const std::string& path) {
  return vehicle_params_from_json(read_json_file(path), path);
}

}  // namespace calmride::vehicle
