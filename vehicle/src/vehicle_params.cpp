#include "calmride/vehicle/vehicle_params.hpp"

#include "calmride/scenarios/input_error.hpp"
#include "calmride/scenarios/json_fields.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace calmride::vehicle {
namespace {
constexpr double kGravity = 9.80665;  // m/s^2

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
          {"friction", &VehicleParams::friction}};
}
}  // namespace

double VehicleParams::max_lateral_acceleration() const { return friction * kGravity; }

double VehicleParams::drive_force_limit(double v) const {
  return v > 0.0 ? std::min(max_drive_force, max_drive_power / v) : max_drive_force;
}

void validate(const VehicleParams& p, const std::string& source) {
  for (const auto& [name, member] : fields())
    if (!(p.*member > 0.0)) throw InputError(source, name, number_text(p.*member), "must be a positive number");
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

VehicleParams read_vehicle_params(const std::string& path) {
  const nlohmann::json document = read_json_file(path);
  const JsonFields f(document, path, "");
  VehicleParams p;
  for (const auto& [name, member] : fields()) p.*member = f.number(name, p.*member);
  f.reject_unknown_keys();
  validate(p, path);
  return p;
}

}  // namespace calmride::vehicle
