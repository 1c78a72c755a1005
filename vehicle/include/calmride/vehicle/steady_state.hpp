#pragma once
// The car in quasi-steady motion, in closed form: what each wheel carries when
// the centre of mass accelerates at a_x along and a_y across its path at speed v
// on a flat road. Loads from the static split, the longitudinal transfer m a_x h / L
// and the lateral transfer shared by the axles' roll stiffnesses (springs and
// anti-roll bars, with gravity's moment on the rolled body); axle side forces
// from the yaw balance, shared within an axle by load (load-proportional
// cornering stiffness); the front drive through an open differential (equal
// force per wheel) against a_x, the resistances and the tires' induced drag
// (sum of F_y sin(alpha), alpha from the Fiala curve); the brake as the car shares it.
// The planned-limit check's model of the car, and the reference the vehicle tests hold both models to.
#include "calmride/vehicle/vehicle_params.hpp"

#include <array>

namespace calmride::vehicle {

struct WheelDemand {
  double normal_load = 0.0;                  // N
  double longitudinal = 0.0, lateral = 0.0;  // N, + forward, + left
  double friction_use = 0.0;                 // |(F_x, F_y)| / (mu F_z); infinite on a lifted wheel
};

struct SteadyDemand {
  std::array<WheelDemand, 4> wheels;  // front left, front right, rear left, rear right
  double friction_use = 0.0;          // the worst wheel's
};

SteadyDemand steady_demand(const VehicleParams& params, double ax, double ay, double v);

}  // namespace calmride::vehicle
