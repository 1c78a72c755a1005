#include "calmride/vehicle/steady_state.hpp"

#include "calmride/core/constants.hpp"
#include "tire_vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::vehicle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The slip angle (rad, >= 0) at which a Fiala tire of cornering coefficient c
// (N/rad per N of load) and friction mu carries `share` of its load sideways;
// the sliding angle at and beyond mu. Bisection: the curve rises monotonically to it.
double slip_angle(double share, double c, double mu) {
  const double sliding = std::atan(3.0 * mu / c);
  if (share >= mu) return sliding;
  double lo = 0.0, hi = sliding;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (-internal::fiala_lateral_force(std::tan(mid), c, mu) < share ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

SteadyDemand steady_demand(const VehicleParams& p, double ax, double ay, double v) {
  const double g = core::kGravity, m = p.mass, h = p.cog_height, L = p.wheelbase, t = p.track_width;
  const double lf = p.cog_to_front, lr = p.cog_to_rear(), mu = p.friction;
  // Roll stiffness per axle (N m/rad): springs k t^2 / 2, bar k_bar t^2. Gravity's moment
  // on the rolled body (m g h phi) raises the moment the suspension carries.
  const double roll_front = p.suspension_stiffness * t * t / 2.0 + p.anti_roll_stiffness_front * t * t;
  const double roll_rear = p.suspension_stiffness * t * t / 2.0 + p.anti_roll_stiffness_rear * t * t;
  const double roll = roll_front + roll_rear, moment_gain = roll / (roll - m * g * h);
  SteadyDemand out;
  if (!(moment_gain > 0.0)) {
    out.friction_use = kInf;
    return out;
  }
  const double roll_moment = m * ay * h * moment_gain;  // N m, + unloads the left wheels
  const double axle_load[2] = {m * (g * lr - ax * h) / L, m * (g * lf + ax * h) / L};
  const double transfer[2] = {roll_front / roll * roll_moment / t, roll_rear / roll * roll_moment / t};
  const double axle_side[2] = {m * ay * lr / L, m * ay * lf / L};
  const double nominal[2] = {p.cornering_stiffness_front, p.cornering_stiffness_rear};
  const double static_axle[2] = {m * g * lr / L, m * g * lf / L};
  double induced_drag = 0.0;
  for (int a = 0; a < 2; ++a) {
    const double share = axle_load[a] > 0.0 ? std::abs(axle_side[a]) / axle_load[a] : kInf;
    induced_drag += std::abs(axle_side[a]) * std::sin(slip_angle(share, nominal[a] * 2.0 / static_axle[a], mu));
  }
  const double tangential = m * ax + p.resistance(v) + induced_drag;  // N the wheels must push (+) or brake (-)
  double capacity = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t a = k / 2;
    WheelDemand& w = out.wheels[k];
    w.normal_load = axle_load[a] / 2.0 + (k % 2 == 0 ? -transfer[a] : transfer[a]);
    w.lateral = axle_load[a] > 0.0 ? axle_side[a] * w.normal_load / axle_load[a] : 0.0;
    capacity += mu * std::max(w.normal_load, 0.0);
  }
  for (std::size_t k = 0; k < 4; ++k) {
    WheelDemand& w = out.wheels[k];
    if (tangential >= 0.0)
      w.longitudinal = k < 2 ? tangential / 2.0 : 0.0;  // front drive, open differential
    else if (p.brake_force_distribution)
      w.longitudinal = capacity > 0.0 ? tangential * mu * std::max(w.normal_load, 0.0) / capacity : 0.0;
    else
      w.longitudinal = tangential * (k < 2 ? p.front_brake_share : 1.0 - p.front_brake_share) / 2.0;
    w.friction_use = w.normal_load > 0.0 ? std::hypot(w.longitudinal, w.lateral) / (mu * w.normal_load) : kInf;
    out.friction_use = std::max(out.friction_use, w.friction_use);
  }
  return out;
}

}  // namespace calmride::vehicle
