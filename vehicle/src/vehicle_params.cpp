#include "calmride/vehicle/vehicle_params.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace calmride::vehicle {
namespace {
using core::kGravity;

// One table drives both validation and JSON reading, so names never diverge.
std::vector<std::pair<const char*, double VehicleParams::*>> fields() {
  return {{"mass", &VehicleParams::mass},
          {"yaw_inertia", &VehicleParams::yaw_inertia},
          {"cog_height", &VehicleParams::cog_height},
          {"wheelbase", &VehicleParams::wheelbase},
          {"cog_to_front", &VehicleParams::cog_to_front},
          {"track_width", &VehicleParams::track_width},
          {"body_width", &VehicleParams::body_width},
          {"wheel_radius", &VehicleParams::wheel_radius},
          {"max_steer", &VehicleParams::max_steer},
          {"max_steer_rate", &VehicleParams::max_steer_rate},
          {"max_drive_force", &VehicleParams::max_drive_force},
          {"max_drive_power", &VehicleParams::max_drive_power},
          {"max_brake_force", &VehicleParams::max_brake_force},
          {"friction", &VehicleParams::friction},
          {"suspension_stiffness", &VehicleParams::suspension_stiffness},
          {"suspension_damping", &VehicleParams::suspension_damping},
          {"suspension_rest_length", &VehicleParams::suspension_rest_length},
          {"suspension_travel", &VehicleParams::suspension_travel},
          {"max_suspension_force", &VehicleParams::max_suspension_force},
          {"cornering_stiffness_front", &VehicleParams::cornering_stiffness_front},
          {"cornering_stiffness_rear", &VehicleParams::cornering_stiffness_rear},
          {"steer_time_constant", &VehicleParams::steer_time_constant},
          {"steer_dead_time", &VehicleParams::steer_dead_time},
          {"drive_time_constant", &VehicleParams::drive_time_constant},
          {"drive_dead_time", &VehicleParams::drive_dead_time},
          {"rolling_resistance", &VehicleParams::rolling_resistance},
          {"drag_area", &VehicleParams::drag_area},
          {"air_density", &VehicleParams::air_density},
          {"front_brake_share", &VehicleParams::front_brake_share}};
}

// Fields that may be zero (dead times, resistances).
bool may_be_zero(const std::string& name) {
  return name == "steer_dead_time" || name == "drive_dead_time" || name == "rolling_resistance" || name == "drag_area" ||
         name == "air_density" || name == "front_brake_share";
}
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
  for (const auto& [name, member] : fields()) {
    const double v = p.*member;
    if (!std::isfinite(v) || v < 0.0 || (v == 0.0 && !may_be_zero(name)))
      throw InputError(source, name, number_text(v), may_be_zero(name) ? "must be a non-negative number" : "must be a positive number");
  }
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
  if (p.track_width > p.body_width)
    throw InputError(source, "track_width", number_text(p.track_width),
                     "must not exceed body_width = " + number_text(p.body_width));
  if (p.max_steer >= 1.5)
    throw InputError(source, "max_steer", number_text(p.max_steer), "must be below 1.5 rad");
  if (p.friction > 2.0) throw InputError(source, "friction", number_text(p.friction), "must be at most 2");
}

VehicleParams vehicle_params_from_json(const nlohmann::json& object, const std::string& source) {
  const JsonFields f(object, source, "");
  VehicleParams p;
  for (const auto& [name, member] : fields()) p.*member = f.number(name, p.*member);
  f.reject_unknown_keys();
  validate(p, source);
  return p;
}

nlohmann::json to_json(const VehicleParams& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, member] : fields()) j[name] = p.*member;
  return j;
}

VehicleParams read_vehicle_params(const std::string& path) { return vehicle_params_from_json(read_json_file(path), path); }

}  // namespace calmride::vehicle
