// Open-loop checks of both vehicle models (vehicle/manoeuvres.hpp) against
// textbook vehicle dynamics, at two step sizes: understeer gradient (constant
// steer, a_y ~ 0.4 m/s^2), step steer 0.02 rad at 20 m/s, braking on 40 kN,
// peak drive power, drift at rest. Resistances off except for power and drift.
// Prints the reference figures of the linear single-track model and a Markdown table.
// Usage: vehicle_checks
#include "calmride/vehicle/manoeuvres.hpp"

#include <cstdio>

using namespace calmride::vehicle;

int main() {
  const VehicleParams p = without_resistances();
  VehicleParams hard = p;
  hard.max_brake_force = 40000.0;
  const double v = 20.0, reference_steady = v * 0.02 / (p.wheelbase + p.understeer_gradient() * v * v);
  std::printf("reference (linear single-track): understeer gradient %.5f rad/(m/s^2); step steer 0.02 rad at 20 m/s: "
              "steady yaw rate %.4f rad/s; mu g %.3f m/s^2; max drive power %.1f kW\n\n",
              p.understeer_gradient(), reference_steady, p.max_lateral_acceleration(), p.max_drive_power / 1e3);
  std::printf("| model | dt (ms) | K at 10 / 15 / 20 / 25 m/s | steady yaw rate (rad/s) | 90%% rise (s) | braking (m/s^2) | peak power (kW) | drift at rest, 30 s (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (Model model : {Model::tire, Model::raycast})
    for (double dt : {1e-3, 5e-4}) {
      const StepResponse step = step_steer(p, model, 20.0, 0.02, dt);
      std::printf("| %s | %.1f | %.5f / %.5f / %.5f / %.5f | %.4f | %.3f | %.3f | %.1f | %.4f |\n", to_string(model), dt * 1e3,
                  constant_steer(p, model, 10.0, dt).understeer, constant_steer(p, model, 15.0, dt).understeer,
                  constant_steer(p, model, 20.0, dt).understeer, constant_steer(p, model, 25.0, dt).understeer,
                  step.steady_yaw_rate, step.rise_time, braking_deceleration(hard, model, 40000.0, dt),
                  peak_drive_power(VehicleParams{}, model, dt) / 1e3, drift_at_rest(VehicleParams{}, model, dt) * 1e3);
    }
}
