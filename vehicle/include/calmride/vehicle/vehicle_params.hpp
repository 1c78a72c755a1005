#pragma once
// Vehicle parameters (SI units). Defaults resemble the paper's test car, a
// compact SUV (Hyundai Tucson hybrid: ~1.65 t, wheelbase ~2.68 m).
#include <string>

namespace calmride::vehicle {

struct VehicleParams {
  double mass = 1650.0;            // kg
  double yaw_inertia = 2900.0;     // kg m^2
  double cog_height = 0.60;        // m above ground
  double wheelbase = 2.68;         // m
  double cog_to_front = 1.20;      // m, CoG to front axle
  double track_width = 1.62;       // m
  double body_width = 1.87;        // m
  double wheel_radius = 0.35;      // m
  double max_steer = 0.61;         // rad at the road wheels (~35 deg)
  double max_steer_rate = 0.70;    // rad/s at the road wheels
  double max_drive_force = 6500.0; // N at the wheels
  double max_drive_power = 120e3;  // W at the wheels
  double max_brake_force = 16000.0;// N, total
  double friction = 0.9;           // tire-road friction coefficient mu

  double max_lateral_acceleration() const;  // mu * g, m/s^2
  // Largest drive force available at speed v (force and power limits), N.
  double drive_force_limit(double v) const;
};

// Throws calmride::InputError naming `source`, the field and the value.
void validate(const VehicleParams& params, const std::string& source);
// Reads a JSON object of VehicleParams fields (unknown keys are errors).
VehicleParams read_vehicle_params(const std::string& path);

}  // namespace calmride::vehicle
