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
  double sideslip;  // rad at the centre of mass, + velocity left of the heading
};
ConstantSteer constant_steer(const VehicleParams& params, Model model, double v, double dt);

// Step steer of `steer` rad at speed v after 1 s straight (ISO 7401-style), 4 s:
// the final yaw rate, the time from the step to 90% of it (s), and the
// overshoot of the lateral acceleration (10 ms means) over its final value (fraction).
struct StepResponse {
  double steady_yaw_rate, rise_time, ay_overshoot;
};
StepResponse step_steer(const VehicleParams& params, Model model, double v, double steer, double dt);

// Braking on `command` N from 25 m/s: the mean deceleration (m/s^2) from 0.3 s
// after the command (the force has built up) until 3 m/s.
double braking_deceleration(const VehicleParams& params, Model model, double command, double dt);

// Full drive force from 5 m/s for 8 s: the largest delivered force x speed (W).
double peak_drive_power(const VehicleParams& params, Model model, double dt);

// At rest for 30 s after 1 s of settling, holding `brake` N on the brakes: the
// horizontal drift (m) and the largest |a_x| in those 30 s (m/s^2).
struct AtRest {
  double drift, peak_ax;
};
AtRest at_rest(const VehicleParams& params, Model model, double dt, double brake = 0.0);

// Ramp steer to the left at constant speed v (ISO 4138's slow increase): the
// steering grows for 0.4 m/s^2 more per second until the car stops gaining
// lateral acceleration. The largest 0.2 s-mean a_y (m/s^2) and the worst wheel's
// friction use there; the roll gradient (rad per m/s^2, + rolling out of the
// turn, fitted between 0.1 and 0.5 mu g); whether a wheel went past full
// compression (onto its bump stop) below 0.9 mu g.
struct RampSteer {
  double peak_ay, use_at_peak, roll_gradient;
  bool bump_stop_below_09_mu_g;
};
RampSteer ramp_steer(const VehicleParams& params, Model model, double v, double dt);

// Braking in a turn: a steady turn at `ay` m/s^2 at speed v (constant steer),
// then `brake` N held with the steering fixed until 5 m/s. The largest |sideslip|
// (rad) and yaw rate against the steady one while braking, and the mean deceleration (m/s^2).
struct BrakeInTurn {
  double peak_sideslip, peak_yaw_rate_ratio, deceleration;
  bool any_wheel_locked;
};
BrakeInTurn brake_in_turn(const VehicleParams& params, Model model, double v, double ay, double brake, double dt);

}  // namespace calmride::vehicle
