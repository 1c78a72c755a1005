#include "calmride/vehicle/manoeuvres.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace calmride::vehicle {
namespace {
int steps(double seconds, double dt) { return static_cast<int>(std::lround(seconds / dt)); }
}  // namespace

VehicleParams without_resistances(VehicleParams p) {
  p.rolling_resistance = p.drag_area = 0.0;
  return p;
}

Command hold_speed(const Vehicle& car, double v, double steer) {
  Command c;
  c.steer = steer;
  c.drive_force = std::max(0.0, 3000.0 * (v - car.state().speed) + car.params().resistance(v));
  return c;
}

ConstantSteer constant_steer(const VehicleParams& p, Model model, double v, double dt) {
  const double ay = 0.4, steer = p.wheelbase * ay / (v * v) + p.understeer_gradient() * ay;
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  for (int i = 0; i < steps(10.0, dt); ++i) car.step(hold_speed(car, v, steer));
  const double r = car.state().yaw_rate, speed = car.state().speed;
  return {r, (steer - p.wheelbase * r / speed) / (speed * r)};
}

StepResponse step_steer(const VehicleParams& p, Model model, double v, double steer, double dt) {
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  for (int i = 0; i < steps(1.0, dt); ++i) car.step(hold_speed(car, v, 0.0));
  std::vector<double> r;
  for (int i = 0; i < steps(4.0, dt); ++i) {
    car.step(hold_speed(car, v, steer));
    r.push_back(car.state().yaw_rate);
  }
  StepResponse out{r.back(), 0.0};
  const auto reached = std::find_if(r.begin(), r.end(), [&](double x) { return x >= 0.9 * out.steady_yaw_rate; });
  out.rise_time = static_cast<double>(reached - r.begin() + 1) * dt;
  return out;
}

double braking_deceleration(const VehicleParams& p, Model model, double command, double dt) {
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, 25.0);
  Command c;
  c.brake_force = command;
  for (int i = 0; i < steps(0.3, dt); ++i) car.step(c);
  const double v0 = car.state().speed, t0 = car.state().t;
  while (car.state().speed > 3.0 && car.state().t < 30.0) car.step(c);
  return (v0 - car.state().speed) / (car.state().t - t0);
}

double peak_drive_power(const VehicleParams& p, Model model, double dt) {
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, 5.0);
  Command c;
  c.drive_force = 1e5;
  double peak = 0.0;
  for (int i = 0; i < steps(8.0, dt); ++i) {
    car.step(c);
    peak = std::max(peak, car.state().drive_force * car.state().speed);
  }
  return peak;
}

double drift_at_rest(const VehicleParams& p, Model model, double dt) {
  Vehicle car(p, model, dt, 5.0, -3.0, 0.7, 0.0);
  for (int i = 0; i < steps(1.0, dt); ++i) car.step({});
  const Eigen::Vector3d settled = car.state().position;
  for (int i = 0; i < steps(30.0, dt); ++i) car.step({});
  return (car.state().position - settled).head<2>().norm();
}

}  // namespace calmride::vehicle
