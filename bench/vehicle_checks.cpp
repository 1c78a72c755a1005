// Open-loop checks of both vehicle models (vehicle/manoeuvres.hpp) against
// textbook vehicle dynamics and against each other, at 1, 2 and 5 ms:
// understeer gradient (constant steer, a_y ~ 0.4 m/s^2), yaw gain and sideslip
// at 15 and 25 m/s, step steer 0.02 rad at 20 m/s (rise time, a_y overshoot),
// braking on 40 kN, peak drive power, standing braked, the ramp-steer limit,
// roll gradient and bump stops, and full braking in a 0.5 mu g turn with and
// without ABS/EBD. Resistances off except for power, standing and the ramp.
// Prints the linear single-track model's figures and Markdown tables.
// Usage: vehicle_checks
#include "calmride/vehicle/manoeuvres.hpp"

#include <cmath>
#include <cstdio>

using namespace calmride::vehicle;

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

// The linear single-track model's steady yaw gain (1/s) and sideslip (rad) per rad of steer at speed v.
struct SteadyReference {
  double yaw_gain, sideslip_per_steer;
};
SteadyReference steady_reference(const VehicleParams& p, double v) {
  const double r = v / (p.wheelbase + p.understeer_gradient() * v * v);  // yaw rate per rad
  const double axle_rear = 2.0 * p.cornering_stiffness_rear;
  return {r, r / v * (p.cog_to_rear() - p.mass * p.cog_to_front * v * v / (axle_rear * p.wheelbase))};
}

void single_track_table(const VehicleParams& p) {
  std::printf(
      "| model | dt (ms) | K at 10 / 15 / 20 / 25 m/s | yaw gain 15 / 25 m/s (1/s) | sideslip 15 / 25 m/s (deg) | "
      "step: steady r (rad/s) | 90%% rise (s) | a_y overshoot | braking (m/s^2) | peak power (kW) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  const SteadyReference r15 = steady_reference(p, 15.0), r25 = steady_reference(p, 25.0);
  std::printf(
      "| single-track | – | %.5f | %.2f / %.2f | per steer: %.3f / %.3f deg/deg | %.4f | – | – | ≤ %.3f | %.1f |\n",
      p.understeer_gradient(), r15.yaw_gain, r25.yaw_gain, r15.sideslip_per_steer, r25.sideslip_per_steer,
      20.0 * 0.02 / (p.wheelbase + p.understeer_gradient() * 400.0), p.max_lateral_acceleration(),
      p.max_drive_power / 1e3);
  VehicleParams hard = p;
  hard.max_brake_force = 40000.0;
  for (Model model : {Model::tire, Model::raycast})
    for (double dt : {1e-3, 2e-3, 5e-3}) {
      const StepResponse step = step_steer(p, model, 20.0, 0.02, dt);
      const ConstantSteer c15 = constant_steer(p, model, 15.0, dt), c25 = constant_steer(p, model, 25.0, dt);
      const double steer15 = p.wheelbase * 0.4 / 225.0 + p.understeer_gradient() * 0.4,
                   steer25 = p.wheelbase * 0.4 / 625.0 + p.understeer_gradient() * 0.4;
      std::printf(
          "| %s | %.0f | %.5f / %.5f / %.5f / %.5f | %.2f / %.2f | %.3f / %.3f (%.3f / %.3f per steer) | %.4f | %.3f | "
          "%.3f | %.3f | %.1f |\n",
          to_string(model), dt * 1e3, constant_steer(p, model, 10.0, dt).understeer, c15.understeer,
          constant_steer(p, model, 20.0, dt).understeer, c25.understeer, c15.yaw_rate / steer15, c25.yaw_rate / steer25,
          c15.sideslip * kDeg, c25.sideslip * kDeg, c15.sideslip / steer15, c25.sideslip / steer25,
          step.steady_yaw_rate, step.rise_time, step.ay_overshoot, braking_deceleration(hard, model, 40000.0, dt),
          peak_drive_power(VehicleParams{}, model, dt) / 1e3);
    }
}

void limits_table() {
  const VehicleParams p;
  const double mu_g = p.max_lateral_acceleration();
  std::printf(
      "\n| model | dt (ms) | braked at rest: drift 30 s (mm) / peak a_x (m/s^2) | ramp-steer limit 15 / 20 / 25 m/s "
      "(mu g) | worst wheel's use there | roll gradient (deg per m/s^2) | bump stop below 0.9 mu g |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (Model model : {Model::tire, Model::raycast})
    for (double dt : {1e-3, 2e-3, 5e-3}) {
      const AtRest rest = at_rest(p, model, dt, p.max_brake_force);
      const RampSteer a = ramp_steer(p, model, 15.0, dt), b = ramp_steer(p, model, 20.0, dt),
                      c = ramp_steer(p, model, 25.0, dt);
      std::printf("| %s | %.0f | %.3f / %.3f | %.3f / %.3f / %.3f | %.3f / %.3f / %.3f | %.3f | %s |\n",
                  to_string(model), dt * 1e3, rest.drift * 1e3, rest.peak_ax, a.peak_ay / mu_g, b.peak_ay / mu_g,
                  c.peak_ay / mu_g, a.use_at_peak, b.use_at_peak, c.use_at_peak, b.roll_gradient * kDeg,
                  a.bump_stop_below_09_mu_g || b.bump_stop_below_09_mu_g || c.bump_stop_below_09_mu_g ? "yes" : "no");
    }
}

void brake_in_turn_table() {
  std::printf(
      "\n| model | brakes | full brake (16 kN) in a steady 0.5 mu g turn at 20 m/s: peak |sideslip| (deg) | peak yaw "
      "rate / steady | deceleration (m/s^2) | a wheel locked | straight line, mean decel (mu g) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (Model model : {Model::tire, Model::raycast})
    for (bool assisted : {true, false}) {
      VehicleParams p;
      p.anti_lock_brakes = p.brake_force_distribution = assisted;
      const BrakeInTurn b = brake_in_turn(p, model, 20.0, 0.5 * p.max_lateral_acceleration(), p.max_brake_force, 1e-3);
      std::printf(
          "| %s | %s | %.2f | %.2f | %.2f | %s | %.3f |\n", to_string(model),
          assisted ? "ABS + EBD" : "fixed 60/40, no ABS", b.peak_sideslip * kDeg, b.peak_yaw_rate_ratio, b.deceleration,
          b.any_wheel_locked ? "yes" : "no",
          braking_deceleration(without_resistances(p), model, p.max_brake_force, 1e-3) / p.max_lateral_acceleration());
    }
}

}  // namespace

int main() {
  const VehicleParams p = without_resistances();
  std::printf("reference: linear single-track model with the same parameters; mu g %.3f m/s^2\n\n",
              p.max_lateral_acceleration());
  single_track_table(p);
  limits_table();
  brake_in_turn_table();
}
