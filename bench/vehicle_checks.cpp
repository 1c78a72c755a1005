// Open-loop checks of both vehicle models against textbook vehicle dynamics (the
// linear single-track model with the same parameters), at two step sizes:
// understeer gradient (constant steer, a_y ~ 0.4 m/s^2), step steer at 20 m/s,
// braking on 40 kN, peak drive power, drift at rest. Prints a Markdown table.
// Usage: vehicle_checks
#include "calmride/vehicle/vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace calmride::vehicle;

namespace {

VehicleParams no_resistance() {
  VehicleParams p;
  p.rolling_resistance = p.drag_area = 0.0;
  return p;
}

int steps(double seconds, double dt) { return static_cast<int>(std::lround(seconds / dt)); }

Command hold(const Vehicle& car, double v, double steer) {
  Command c;
  c.steer = steer;
  c.drive_force = std::max(0.0, 3000.0 * (v - car.state().speed) + car.params().resistance(v));
  return c;
}

double understeer(Model model, double v, double dt) {
  const VehicleParams p = no_resistance();
  const double ay = 0.4, steer = p.wheelbase * ay / (v * v) + p.understeer_gradient() * ay;
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  for (int i = 0; i < steps(10.0, dt); ++i) car.step(hold(car, v, steer));
  const double r = car.state().yaw_rate, s = car.state().speed;
  return (steer - p.wheelbase * r / s) / (s * r);
}

void step_steer(Model model, double dt, double& steady, double& rise) {
  const VehicleParams p = no_resistance();
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, 20.0);
  for (int i = 0; i < steps(1.0, dt); ++i) car.step(hold(car, 20.0, 0.0));
  std::vector<double> r;
  for (int i = 0; i < steps(4.0, dt); ++i) car.step(hold(car, 20.0, 0.02)), r.push_back(car.state().yaw_rate);
  steady = r.back();
  rise = 0.0;
  for (std::size_t i = 0; i < r.size() && rise == 0.0; ++i)
    if (r[i] >= 0.9 * steady) rise = static_cast<double>(i + 1) * dt;
}

double braking(Model model, double dt) {
  VehicleParams p = no_resistance();
  p.max_brake_force = 40000.0;
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, 25.0);
  Command c;
  c.brake_force = 40000.0;
  for (int i = 0; i < steps(0.3, dt); ++i) car.step(c);
  const double v0 = car.state().speed, t0 = car.state().t;
  while (car.state().speed > 3.0) car.step(c);
  return (v0 - car.state().speed) / (car.state().t - t0);
}

double peak_power(Model model, double dt) {
  Vehicle car(VehicleParams{}, model, dt, 0.0, 0.0, 0.0, 5.0);
  Command c;
  c.drive_force = 1e5;
  double peak = 0.0;
  for (int i = 0; i < steps(8.0, dt); ++i) car.step(c), peak = std::max(peak, car.state().drive_force * car.state().speed);
  return peak;
}

double drift_at_rest(Model model, double dt) {
  Vehicle car(VehicleParams{}, model, dt, 5.0, -3.0, 0.7, 0.0);
  for (int i = 0; i < steps(1.0, dt); ++i) car.step({});
  const Eigen::Vector3d settled = car.state().position;
  for (int i = 0; i < steps(30.0, dt); ++i) car.step({});
  return (car.state().position - settled).head<2>().norm();
}

}  // namespace

int main() {
  const VehicleParams p = no_resistance();
  const double v = 20.0, reference_steady = v * 0.02 / (p.wheelbase + p.understeer_gradient() * v * v);
  std::printf("reference (linear single-track): understeer gradient %.5f rad/(m/s^2); step steer 0.02 rad at 20 m/s: "
              "steady yaw rate %.4f rad/s; mu g %.3f m/s^2; max drive power %.1f kW\n\n",
              p.understeer_gradient(), reference_steady, p.max_lateral_acceleration(), p.max_drive_power / 1e3);
  std::printf("| model | dt (ms) | K at 10 / 15 / 20 / 25 m/s | steady yaw rate (rad/s) | 90%% rise (s) | braking (m/s^2) | peak power (kW) | drift at rest, 30 s (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (Model model : {Model::tire, Model::raycast})
    for (double dt : {1e-3, 5e-4}) {
      double steady = 0.0, rise = 0.0;
      step_steer(model, dt, steady, rise);
      std::printf("| %s | %.1f | %.5f / %.5f / %.5f / %.5f | %.4f | %.3f | %.3f | %.1f | %.4f |\n", to_string(model), dt * 1e3,
                  understeer(model, 10.0, dt), understeer(model, 15.0, dt), understeer(model, 20.0, dt), understeer(model, 25.0, dt),
                  steady, rise, braking(model, dt), peak_power(model, dt) / 1e3, drift_at_rest(model, dt) * 1e3);
    }
}
