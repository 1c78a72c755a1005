#include "calmride/vehicle/manoeuvres.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace calmride::vehicle {
namespace {
int steps(double seconds, double dt) { return static_cast<int>(std::lround(seconds / dt)); }

// The mean of the last `n` values pushed (fewer at the start).
class WindowMean {
 public:
  explicit WindowMean(std::size_t n) : values_(std::max<std::size_t>(n, 1), 0.0) {}
  double push(double x) {
    sum_ += x - values_[next_];
    values_[next_] = x;
    next_ = (next_ + 1) % values_.size();
    count_ = std::min(count_ + 1, values_.size());
    return sum_ / static_cast<double>(count_);
  }

 private:
  std::vector<double> values_;
  std::size_t next_ = 0, count_ = 0;
  double sum_ = 0.0;
};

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
  return {r, (steer - p.wheelbase * r / speed) / (speed * r), std::atan2(car.state().lateral_speed, speed)};
}

StepResponse step_steer(const VehicleParams& p, Model model, double v, double steer, double dt) {
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  for (int i = 0; i < steps(1.0, dt); ++i) car.step(hold_speed(car, v, 0.0));
  std::vector<double> r;
  WindowMean ay_mean(static_cast<std::size_t>(std::lround(0.01 / dt)));
  double peak_ay = 0.0, ay = 0.0;
  for (int i = 0; i < steps(4.0, dt); ++i) {
    car.step(hold_speed(car, v, steer));
    r.push_back(car.state().yaw_rate);
    ay = ay_mean.push(car.state().ay);
    peak_ay = std::max(peak_ay, ay);
  }
  StepResponse out{r.back(), 0.0, peak_ay / ay - 1.0};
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

AtRest at_rest(const VehicleParams& p, Model model, double dt, double brake) {
  Vehicle car(p, model, dt, 5.0, -3.0, 0.7, 0.0);
  Command c;
  c.brake_force = brake;
  for (int i = 0; i < steps(1.0, dt); ++i) car.step(c);
  const Eigen::Vector3d settled = car.state().position;
  double peak_ax = 0.0;
  for (int i = 0; i < steps(30.0, dt); ++i) {
    car.step(c);
    peak_ax = std::max(peak_ax, std::abs(car.state().ax));
  }
  return {(car.state().position - settled).head<2>().norm(), peak_ax};
}

namespace {

double worst_wheel_use(const Vehicle& car) {
  double use = 0.0;
  for (const WheelState& w : car.wheels()) use = std::max(use, w.friction_use);
  return use;
}

}  // namespace

RampSteer ramp_steer(const VehicleParams& p, Model model, double v, double dt) {
  const double mu_g = p.max_lateral_acceleration();
  // The steering the linear model needs per m/s^2 of a_y; ramped for 0.4 m/s^2 per second, to 1.3 mu g.
  const double steer_per_ay = p.wheelbase / (v * v) + std::max(0.0, p.understeer_gradient());
  const double duration = 1.3 * mu_g / 0.4, full_compression = p.suspension_rest_length - p.suspension_travel;
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  WindowMean ay_mean(static_cast<std::size_t>(std::lround(0.2 / dt)));
  RampSteer out{0.0, 0.0, 0.0, false};
  double roll_ay = 0.0, ay_ay = 0.0;
  for (int i = 0; i < steps(duration, dt); ++i) {
    car.step(hold_speed(car, v, steer_per_ay * 0.4 * car.state().t));
    const double ay = ay_mean.push(car.state().ay);
    if (ay > out.peak_ay) out.peak_ay = ay, out.use_at_peak = worst_wheel_use(car);
    if (ay > 0.1 * mu_g && ay < 0.5 * mu_g) roll_ay += car.state().roll * ay, ay_ay += ay * ay;
    if (ay < 0.9 * mu_g)
      for (const WheelState& w : car.wheels())
        out.bump_stop_below_09_mu_g |= w.in_contact && w.suspension_length < full_compression;
    if (ay < 0.8 * out.peak_ay) break;  // past the limit: sliding out
  }
  // The body rolls out of the turn: positive roll (left side up) in this left turn.
  out.roll_gradient = ay_ay > 0.0 ? roll_ay / ay_ay : 0.0;
  return out;
}

BrakeInTurn brake_in_turn(const VehicleParams& p, Model model, double v, double ay, double brake, double dt) {
  const double steer = p.wheelbase * ay / (v * v) + p.understeer_gradient() * ay;
  Vehicle car(p, model, dt, 0.0, 0.0, 0.0, v);
  for (int i = 0; i < steps(6.0, dt); ++i) car.step(hold_speed(car, v, steer));
  const double steady_yaw_rate = car.state().yaw_rate;
  BrakeInTurn out{0.0, 0.0, 0.0, false};
  Command c;
  c.steer = steer, c.brake_force = brake;
  const double t_start = car.state().t;
  double v0 = 0.0, t0 = 0.0;
  while (car.state().speed > 5.0 && car.state().t < t_start + 15.0) {
    car.step(c);
    const State& s = car.state();
    if (v0 == 0.0 && s.t >= t_start + 0.3) v0 = s.speed, t0 = s.t;
    out.peak_sideslip = std::max(out.peak_sideslip, std::abs(std::atan2(s.lateral_speed, std::max(s.speed, 0.1))));
    out.peak_yaw_rate_ratio = std::max(out.peak_yaw_rate_ratio, s.yaw_rate / steady_yaw_rate);
    for (const WheelState& w : car.wheels()) out.any_wheel_locked |= w.locked;
  }
  if (car.state().t > t0) out.deceleration = (v0 - car.state().speed) / (car.state().t - t0);
  return out;
}

}  // namespace calmride::vehicle
