#pragma once
// Open-loop test manoeuvres on a Vehicle, as vehicle-dynamics test standards
// describe them. The vehicle tests compare their results with the linear
// single-track model and physics limits; bench/vehicle_checks prints them.
#include "calmride/vehicle/vehicle.hpp"

namespace calmride::vehicle {

// The parameters with rolling resistance and drag off: no drive force is needed
// to hold speed, so none shifts load between the axles.
VehicleParams without_resistances(VehicleParams params = {});

// Holds speed v with the drive force (feedforward on the resistances), steering `steer`.
Command hold_speed(const Vehicle& car, double v, double steer);

// Constant steer at speed v for a_y of about 0.4 m/s^2 (ISO 4138-style, a_y -> 0),
// 10 s: the steady yaw rate (rad/s) and the understeer gradient it gives,
// K = (delta - L r / v) / (v r) (rad per m/s^2).
struct ConstantSteer {
  double yaw_rate, understeer;
};
ConstantSteer constant_steer(const VehicleParams& params, Model model, double v, double dt);

// Step steer of `steer` rad at speed v after 1 s straight (ISO 7401-style), 4 s:
// the final yaw rate and the time from the step to 90% of it (s).
struct StepResponse {
  double steady_yaw_rate, rise_time;
};
StepResponse step_steer(const VehicleParams& params, Model model, double v, double steer, double dt);

// Braking on `command` N from 25 m/s: the mean deceleration (m/s^2) from 0.3 s
// after the command (the force has built up) until 3 m/s.
double braking_deceleration(const VehicleParams& params, Model model, double command, double dt);

// Full drive force from 5 m/s for 8 s: the largest delivered force x speed (W).
double peak_drive_power(const VehicleParams& params, Model model, double dt);

// At rest for 30 s after 1 s of settling: the horizontal drift (m).
double drift_at_rest(const VehicleParams& params, Model model, double dt);

}  // namespace calmride::vehicle
