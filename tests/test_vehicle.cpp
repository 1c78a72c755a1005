// Vehicle physics against physics laws, for both models.
#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/vehicle/manoeuvres.hpp"
#include "calmride/vehicle/steady_state.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace calmride;
using namespace calmride::vehicle;

namespace {

class VehiclePhysics : public ::testing::TestWithParam<Model> {};

// World-frame planar velocity.
Eigen::Vector2d velocity(const State& s) {
  const double c = std::cos(s.heading), n = std::sin(s.heading);
  return {s.speed * c - s.lateral_speed * n, s.speed * n + s.lateral_speed * c};
}

}  // namespace

TEST_P(VehiclePhysics, AtRestOnAFlatRoadItDoesNotCreep) {
  for (double dt : {1e-3, 5e-4})
    EXPECT_LT(at_rest(VehicleParams{}, GetParam(), dt).drift, 1e-4) << dt;  // < 0.1 mm in 30 s
  Vehicle car(VehicleParams{}, GetParam(), 1e-3, 5.0, -3.0, 0.7, 0.0);
  for (int i = 0; i < 1000; ++i) car.step({});  // settle the suspension
  EXPECT_NEAR(car.state().position.z(), VehicleParams{}.cog_height, 0.02);
  EXPECT_NEAR(car.state().heading, 0.7, 1e-6);
  for (const WheelState& w : car.wheels()) {
    EXPECT_TRUE(w.in_contact);
    EXPECT_GT(w.normal_load, 3000.0);
  }
}

// The wheels are where they belong before the first step (wheels.csv's first row
// had them at z = -472 m: logged before Bullet first placed them).
TEST_P(VehiclePhysics, WheelsArePlacedBeforeTheFirstStep) {
  const VehicleParams p;
  const Vehicle car(p, GetParam(), 1e-3, 5.0, -3.0, 0.7, 0.0);
  double load = 0.0;
  for (const WheelState& w : car.wheels()) {
    load += w.normal_load;
    EXPECT_TRUE(w.in_contact);
    EXPECT_NEAR(w.position.z(), p.wheel_radius, 0.01);
    EXPECT_LT((w.position.head<2>() - Eigen::Vector2d(5.0, -3.0)).norm(), p.wheelbase);
  }
  EXPECT_NEAR(load, p.mass * 9.80665, 1e-6 * p.mass);  // the static loads, not uninitialised memory
}

TEST_P(VehiclePhysics, StraightLineAccelerationIsForceOverMass) {
  VehicleParams p;
  p.rolling_resistance = 0.0;
  p.drag_area = 0.0;
  Vehicle car(p, GetParam(), 1e-3, 0.0, 0.0, 0.0, 10.0);
  Command c;
  c.drive_force = 3300.0;
  for (int i = 0; i < 1000; ++i) car.step(c);  // actuator lag settles
  const double v1 = car.state().speed;
  for (int i = 0; i < 3000; ++i) car.step(c);
  EXPECT_NEAR((car.state().speed - v1) / 3.0, 3300.0 / p.mass, 0.02 * 3300.0 / p.mass);
  EXPECT_NEAR(car.state().position.y(), 0.0, 0.05);  // straight
}

TEST_P(VehiclePhysics, SteadyCorneringGivesVSquaredOverR) {
  Vehicle car(VehicleParams{}, GetParam(), 1e-3, 0.0, 0.0, 0.0, 10.0);
  for (int i = 0; i < 8000; ++i) car.step(hold_speed(car, 10.0, 0.08));
  // Radius of the driven circle from positions: the chord over the heading swept in 2 s.
  const Eigen::Vector3d p0 = car.state().position;
  const double h0 = car.state().heading;
  double ay = 0.0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    car.step(hold_speed(car, 10.0, 0.08));
    ay += car.state().ay / n;  // chassis-frame lateral acceleration sensed
  }
  const double swept = car.state().heading - h0;
  const double radius = (car.state().position - p0).head<2>().norm() / (2.0 * std::sin(swept / 2.0));
  const double v = car.state().speed;
  EXPECT_GT(radius, 20.0);
  EXPECT_NEAR(ay, v * v / radius, 0.03 * v * v / radius);
}

// Braked at rest, every wheel's brake could stop the car alone: applied from the
// velocities the other wheels left, together they do not overshoot (they did:
// a_x alternated +-8.8 m/s^2 and the car crept 42 mm per 30 s at 1 ms, 209 at 5 ms).
TEST_P(VehiclePhysics, BrakedAtRestItStandsStill) {
  for (double dt : {1e-3, 2e-3, 5e-3}) {
    const AtRest rest = at_rest(VehicleParams{}, GetParam(), dt, VehicleParams{}.max_brake_force);
    EXPECT_LT(rest.drift, 1e-3) << dt;   // m in 30 s
    EXPECT_LT(rest.peak_ax, 0.1) << dt;  // m/s^2: no oscillation
  }
}

// Friction use is each wheel's force against its own grip, for both models. The
// forces are checked against Newton (the chassis' momentum change, from its
// positions: in a Bullet step x += v dt comes before the vehicle's impulses,
// which the next step's position shows), so the figure is computed from the
// forces that act, not from numbers the model reports.
TEST_P(VehiclePhysics, FrictionUseIsEachWheelsForceOverItsGrip) {
  const VehicleParams p = without_resistances();
  const double dt = 1e-3;
  Vehicle car(p, GetParam(), dt, 0.0, 0.0, 0.3, 15.0);
  std::vector<Eigen::Vector2d> position, force;  // m; N, world, the tires' sum in each step
  double worst_error = 0.0, largest_use = 0.0;
  for (int i = 0; i < 6000; ++i) {
    Command c = hold_speed(car, 15.0, 0.06);
    if (i >= 4000) c.drive_force = 0.0, c.brake_force = 6000.0;  // braking in the turn
    car.step(c);
    position.push_back(car.state().position.head<2>());
    force.push_back(Eigen::Vector2d::Zero());
    for (const WheelState& w : car.wheels()) {
      Eigen::Vector3d left3 = w.orientation.toRotationMatrix().col(1);
      const Eigen::Vector2d left = left3.head<2>().normalized(), forward(left.y(), -left.x());
      force.back() += w.longitudinal_force * forward + w.lateral_force * left;
    }
    if (i < 3000 || i % 97 != 0) continue;
    for (const WheelState& w : car.wheels()) {
      const double own = std::hypot(w.longitudinal_force, w.lateral_force) / (p.friction * w.normal_load);
      EXPECT_NEAR(w.friction_use, own, 1e-9);
      largest_use = std::max(largest_use, w.friction_use);
    }
    const std::size_t n = position.size() - 1;
    const Eigen::Vector2d newton = p.mass * (position[n] - 2.0 * position[n - 1] + position[n - 2]) / (dt * dt);
    worst_error = std::max(worst_error, (newton - force[n - 1]).norm() / force[n - 1].norm());
  }
  EXPECT_LT(worst_error, 1e-3);
  EXPECT_GT(largest_use, 0.5);  // the manoeuvre used the tires
}

// ABS and EBD (on by default): full pedal in a steady 0.5 mu g turn keeps the car
// stable and steerable, and no wheel locks. Without them (a fixed 60/40 split,
// no ABS) the rear wheels lock and the car spins: the test tells the two apart.
TEST_P(VehiclePhysics, BrakingInATurnWithAbsStaysStable) {
  VehicleParams p;
  const BrakeInTurn assisted =
      brake_in_turn(p, GetParam(), 20.0, 0.5 * p.max_lateral_acceleration(), p.max_brake_force, 1e-3);
  EXPECT_LT(assisted.peak_sideslip, 5.0 * core::kDegree);
  EXPECT_LT(assisted.peak_yaw_rate_ratio, 1.2);
  EXPECT_FALSE(assisted.any_wheel_locked);
  EXPECT_GT(assisted.deceleration, 0.9 * p.max_lateral_acceleration());  // it did brake hard
  p.anti_lock_brakes = p.brake_force_distribution = false;
  const BrakeInTurn bare =
      brake_in_turn(p, GetParam(), 20.0, 0.5 * p.max_lateral_acceleration(), p.max_brake_force, 1e-3);
  EXPECT_TRUE(bare.any_wheel_locked);
  EXPECT_GT(bare.peak_sideslip, 10.0 * core::kDegree);
}

// Anti-roll bars: the roll gradient is the analytic one, m h / (K_f + K_r - m g h)
// with K = k t^2 / 2 (springs) + k_bar t^2 per axle (the side forces act at the
// contacts, so the roll axis is on the ground), with and without the bars; no
// wheel reaches its bump stop below 0.9 mu g.
TEST_P(VehiclePhysics, AntiRollBarsSetTheRollGradient) {
  for (bool bars : {true, false}) {
    VehicleParams p;
    if (!bars) p.anti_roll_stiffness_front = p.anti_roll_stiffness_rear = 0.0;
    const double t2 = p.track_width * p.track_width;
    const double roll = p.suspension_stiffness * t2 + (p.anti_roll_stiffness_front + p.anti_roll_stiffness_rear) * t2;
    const double expected = p.mass * p.cog_height / (roll - p.mass * core::kGravity * p.cog_height);
    const RampSteer ramp = ramp_steer(p, GetParam(), 20.0, 1e-3);
    EXPECT_NEAR(ramp.roll_gradient, expected, 0.05 * expected) << (bars ? "with bars" : "without");
    if (bars) {
      EXPECT_FALSE(ramp.bump_stop_below_09_mu_g);
      // A compact SUV: 3.5-4.5 degrees per g.
      EXPECT_GT(ramp.roll_gradient * core::kGravity, 3.5 * core::kDegree);
      EXPECT_LT(ramp.roll_gradient * core::kGravity, 4.5 * core::kDegree);
    }
  }
}

// The closed-form quasi-steady car (the planned-limit check's model) against the
// simulated ramp steer: the lateral acceleration at which its worst wheel
// reaches friction use 1 is the simulated car's limit, within 5 % on the tire
// model (whose Fiala curve it uses for the induced drag) at 10-30 m/s.
TEST(SteadyState, PredictsTheRampSteerLimit) {
  const VehicleParams p;
  for (double v : {10.0, 20.0, 30.0}) {
    double lo = 0.0, hi = 2.0 * p.max_lateral_acceleration();
    for (int i = 0; i < 50; ++i)
      (steady_demand(p, 0.0, 0.5 * (lo + hi), v).friction_use < 1.0 ? lo : hi) = 0.5 * (lo + hi);
    const RampSteer ramp = ramp_steer(p, Model::tire, v, 1e-3);
    EXPECT_NEAR(lo, ramp.peak_ay, 0.05 * ramp.peak_ay) << v << " m/s";
  }
  // At rest nothing is asked of the tires; braking shares the load evenly with EBD.
  EXPECT_NEAR(steady_demand(p, 0.0, 0.0, 0.0).friction_use, 0.0, 1e-12);
  const SteadyDemand braking = steady_demand(p, -5.0, 0.0, 0.0);
  for (const WheelDemand& w : braking.wheels) EXPECT_NEAR(w.friction_use, 5.0 / p.max_lateral_acceleration(), 1e-9);
}

// Ackermann geometry: with ackermann 1 the front wheels' axles meet on the rear axle's line.
TEST(Steering, FullAckermannTurnsAboutOnePoint) {
  VehicleParams p;
  p.ackermann = 1.0;
  Vehicle car(p, Model::tire, 1e-3, 0.0, 0.0, 0.0, 0.0);
  Command c;
  c.steer = 0.4;
  for (int i = 0; i < 2000; ++i) car.step(c);
  const std::array<WheelState, 4> w = car.wheels();
  // Wheel axles (left directions) in the body frame; the car stands still heading +x.
  auto axle_angle = [&](int k) {
    const Eigen::Vector3d left = w[static_cast<std::size_t>(k)].orientation.toRotationMatrix().col(1);
    return std::atan2(-left.x(), left.y());  // the wheel's steer angle
  };
  const double delta = car.state().steer, t = std::tan(delta), y = p.track_width / 2.0;
  EXPECT_NEAR(axle_angle(0), std::atan(p.wheelbase * t / (p.wheelbase - y * t)), 2e-3);  // inner (left) wheel
  EXPECT_NEAR(axle_angle(1), std::atan(p.wheelbase * t / (p.wheelbase + y * t)), 2e-3);
  EXPECT_GT(axle_angle(0), delta);
  EXPECT_LT(axle_angle(1), delta);
}

TEST_P(VehiclePhysics, MaximumCombinedAccelerationIsAboutMuG) {
  const VehicleParams p;
  Vehicle car(p, GetParam(), 1e-3, 0.0, 0.0, 0.0, 15.0);
  double peak = 0.0;
  Eigen::Vector2d last = velocity(car.state());
  for (int i = 1; i <= 4000; ++i) {
    car.step(hold_speed(car, 15.0, 0.35));  // far more steering than the tires can carry
    if (i % 100 == 0) {                     // 0.1 s windows: the contact impulses are spiky step by step
      const Eigen::Vector2d now = velocity(car.state());
      if (i > 1500) peak = std::max(peak, (now - last).norm() / 0.1);
      last = now;
    }
  }
  EXPECT_NEAR(peak, p.max_lateral_acceleration(), 0.1 * p.max_lateral_acceleration());
}

TEST_P(VehiclePhysics, BrakingDistanceDoesNotDependOnTheTimeStep) {
  double distance[2];
  for (int k = 0; k < 2; ++k) {
    Vehicle car(VehicleParams{}, GetParam(), k == 0 ? 1e-3 : 2e-3, 0.0, 0.0, 0.0, 20.0);
    Command c;
    c.brake_force = 10000.0;
    for (int i = 0; i < 20000 && car.state().speed > 0.01; ++i) car.step(c);
    distance[k] = car.state().position.x();
    EXPECT_LT(std::abs(car.state().speed), 0.05);
  }
  EXPECT_NEAR(distance[1], distance[0], 0.02 * distance[0]);
  // Energy: 20 m/s against >= 10 kN (plus resistances) stops within v^2 m / (2 F) plus the lag.
  EXPECT_LT(distance[0], 400.0 * 1650.0 / (2.0 * 10000.0) + 20.0 * 0.2);
}

TEST_P(VehiclePhysics, PositiveSteeringTurnsLeft) {
  Vehicle car(VehicleParams{}, GetParam(), 1e-3, 0.0, 0.0, 0.0, 8.0);
  for (int i = 0; i < 2000; ++i) car.step(hold_speed(car, 8.0, 0.1));
  EXPECT_GT(car.state().yaw_rate, 0.1);
  EXPECT_GT(car.state().position.y(), 0.5);
}

// Braking as hard as the brakes can (40 kN asked, more than the tires carry):
// the deceleration stays at mu g and does not depend on the heading (Bullet's
// stock friction reached 17.8 m/s^2, heading-dependent). Resistances off: this
// measures the tires alone. Over the stop it averages <= 1.02 mu g; in 50 ms
// windows it peaks 3% above mu g while the body dives, because the suspension's
// pitch-heave oscillation briefly raises the sum of the normal loads to 1.034 m g.
TEST_P(VehiclePhysics, BrakingIsLimitedByFriction) {
  VehicleParams p;
  p.max_brake_force = 40000.0;
  p.rolling_resistance = p.drag_area = 0.0;
  const double mu_g = p.max_lateral_acceleration();
  for (double heading : {0.0, 0.9}) {
    Vehicle car(p, GetParam(), 1e-3, 0.0, 0.0, heading, 25.0);
    Command c;
    c.brake_force = 40000.0;
    double peak = 0.0, last = car.state().speed, v_start = 0.0, t_start = 0.0;
    for (int i = 1; i <= 5000 && car.state().speed > 3.0; ++i) {
      car.step(c);
      if (i == 300) v_start = car.state().speed, t_start = car.state().t;  // the brake force has built up
      if (i % 50 == 0) {
        peak = std::max(peak, (last - car.state().speed) / 0.05);
        last = car.state().speed;
      }
    }
    const double mean = (v_start - car.state().speed) / (car.state().t - t_start);
    EXPECT_LE(mean, 1.02 * mu_g) << "heading " << heading;
    EXPECT_GE(mean, 0.97 * mu_g) << "heading " << heading;
    EXPECT_LE(peak, 1.04 * mu_g) << "heading " << heading;
  }
}

// Steady cornering up to the friction limit (steer ramped at 15 m/s): no wheel
// lifts and the body rolls a few degrees, not over (the bump stops carry the
// outer wheels; the stock spring alone topped out at 7 kN and rolled the car).
TEST_P(VehiclePhysics, CorneringToTheFrictionLimitKeepsEveryWheelDown) {
  const VehicleParams p;
  Vehicle car(p, GetParam(), 1e-3, 0.0, 0.0, 0.0, 15.0);
  double peak_ay = 0.0, peak_roll = 0.0, least_load = 1e9;
  for (int i = 0; i < 8000; ++i) {
    const double steer = std::min(0.35, 0.05 + 0.3 * i / 6000.0);
    car.step(hold_speed(car, 15.0, steer));
    if (i < 1000) continue;
    peak_ay = std::max(peak_ay, std::abs(car.state().speed * car.state().yaw_rate));
    peak_roll = std::max(peak_roll, std::abs(car.state().roll));
    for (const WheelState& w : car.wheels()) {
      EXPECT_TRUE(w.in_contact) << "t = " << car.state().t;
      least_load = std::min(least_load, w.normal_load);
    }
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GT(peak_ay, 0.85 * p.max_lateral_acceleration());  // it did reach the limit
  EXPECT_GT(least_load, 0.0);
  EXPECT_LT(peak_roll, 0.15);  // rad
}

INSTANTIATE_TEST_SUITE_P(Models, VehiclePhysics, ::testing::Values(Model::raycast, Model::tire),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

TEST(TireModel, SteadyStateUndersteerMatchesItsParameters) {
  const VehicleParams p;
  // Two speeds on the same steering angle: delta = L/R + K a_y.
  double k_measured[2];
  int n = 0;
  for (double v : {8.0, 12.0}) {
    Vehicle car(p, Model::tire, 1e-3, 0.0, 0.0, 0.0, v);
    const double delta = 0.06;
    for (int i = 0; i < 8000; ++i) car.step(hold_speed(car, v, delta));
    const double radius = car.state().speed / car.state().yaw_rate;
    const double ay = car.state().speed * car.state().yaw_rate;
    k_measured[n++] = (delta - p.wheelbase / radius) / ay;
  }
  for (double k : k_measured) EXPECT_NEAR(k, p.understeer_gradient(), 0.2 * p.understeer_gradient());
  EXPECT_GT(p.understeer_gradient(), 0.0);  // the defaults understeer
}

namespace {

// Resistances off for the comparisons with the linear model: the drive force that
// would balance them shifts load to the rear axle (F h / L), which the
// load-proportional cornering stiffness turns into up to 8% more understeer at
// 25 m/s, an effect the linear model does not have.
// The linear single-track (bicycle) model with calmride's own parameters: axle
// cornering stiffnesses 2 c, the same first-order steering lag and rate limit,
// constant speed v. Integrated with RK4 at 1 ms: yaw rate after a steer step.
struct SingleTrack {
  VehicleParams p;
  double v;
  double yaw_rate_after(double steer, double t) const {
    const double cf = 2.0 * p.cornering_stiffness_front, cr = 2.0 * p.cornering_stiffness_rear;
    const double a = p.cog_to_front, b = p.cog_to_rear(), m = p.mass, iz = p.yaw_inertia;
    auto derivative = [&](const Eigen::Vector2d& x, double delta) {  // x = (beta, r)
      const double af = delta - x(0) - a * x(1) / v, ar = -x(0) + b * x(1) / v;
      return Eigen::Vector2d((cf * af + cr * ar) / (m * v) - x(1), (a * cf * af - b * cr * ar) / iz);
    };
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    double delta = 0.0;
    const double h = 1e-3;
    for (double time = 0.0; time < t - 1e-12; time += h) {
      const double change = std::clamp((steer - delta) * (1.0 - std::exp(-h / p.steer_time_constant)),
                                       -p.max_steer_rate * h, p.max_steer_rate * h);
      delta += change;
      const Eigen::Vector2d k1 = derivative(x, delta), k2 = derivative(x + 0.5 * h * k1, delta),
                            k3 = derivative(x + 0.5 * h * k2, delta), k4 = derivative(x + h * k3, delta);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return x(1);
  }
  double steady_yaw_rate(double steer) const { return v * steer / (p.wheelbase + p.understeer_gradient() * v * v); }
};

}  // namespace

class SingleTrackModels : public ::testing::TestWithParam<Model> {};

TEST_P(SingleTrackModels, UndersteerGradientMatchesTheLinearModel) {
  const double k = VehicleParams{}.understeer_gradient();
  for (double v : {10.0, 15.0, 20.0, 25.0})
    EXPECT_NEAR(constant_steer(without_resistances(), GetParam(), v, 1e-3).understeer, k, 0.05 * k) << v << " m/s";
}

// Steady yaw gain r / delta and sideslip at the centre of mass against the linear
// model: beta = r / v (l_r - m l_f v^2 / (L C_r)), which changes sign near 19 m/s
// (the rear axle's slip angle overtakes l_r / R). Bullet's rigid side constraint
// had a 1.16-1.46x yaw gain and the wrong sign above that speed.
TEST_P(SingleTrackModels, YawGainAndSideslipMatchTheLinearModel) {
  const VehicleParams p = without_resistances();
  for (double v : {15.0, 25.0}) {
    const double steer = p.wheelbase * 0.4 / (v * v) + p.understeer_gradient() * 0.4;
    const double gain = v / (p.wheelbase + p.understeer_gradient() * v * v);
    const double beta =
        gain * steer / v *
        (p.cog_to_rear() - p.mass * p.cog_to_front * v * v / (2.0 * p.cornering_stiffness_rear * p.wheelbase));
    const ConstantSteer c = constant_steer(p, GetParam(), v, 1e-3);
    EXPECT_NEAR(c.yaw_rate / steer, gain, 0.03 * gain) << v << " m/s";
    EXPECT_NEAR(c.sideslip, beta, 0.1 * std::abs(beta)) << v << " m/s";
  }
}

INSTANTIATE_TEST_SUITE_P(Models, SingleTrackModels, ::testing::Values(Model::raycast, Model::tire),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

TEST_P(SingleTrackModels, StepSteerYawRateAndResponseTimeMatchTheLinearModel) {
  const SingleTrack model{without_resistances(), 20.0};
  const StepResponse tire = step_steer(without_resistances(), GetParam(), 20.0, 0.02, 1e-3);
  EXPECT_NEAR(tire.steady_yaw_rate, model.steady_yaw_rate(0.02), 0.05 * model.steady_yaw_rate(0.02));
  // The reference's own time to 90%, from its response sampled every 1 ms.
  double reference_rise = 0.0;
  for (double t = 1e-3; t < 4.0; t += 1e-3)
    if (model.yaw_rate_after(0.02, t) >= 0.9 * model.yaw_rate_after(0.02, 4.0)) {
      reference_rise = t;
      break;
    }
  EXPECT_NEAR(model.yaw_rate_after(0.02, 4.0), model.steady_yaw_rate(0.02), 1e-3 * model.steady_yaw_rate(0.02));
  EXPECT_NEAR(tire.rise_time, reference_rise, 0.15 * reference_rise);
  EXPECT_LT(tire.ay_overshoot, 0.05);  // the linear model is well damped here; the rigid constraint overshot 20 %
}

// The two models against each other on the single-track checks, at 1, 2 and 5 ms:
// within 10 % on every figure (the verdict must not depend on the model more than the physics does).
TEST(SingleTrack, RaycastAndTireModelsAgree) {
  const VehicleParams p = without_resistances();
  for (double dt : {1e-3, 2e-3, 5e-3}) {
    for (double v : {15.0, 25.0}) {
      const ConstantSteer r = constant_steer(p, Model::raycast, v, dt), t = constant_steer(p, Model::tire, v, dt);
      EXPECT_NEAR(r.understeer, t.understeer, 0.1 * t.understeer) << v << " m/s, dt " << dt;
      EXPECT_NEAR(r.yaw_rate, t.yaw_rate, 0.1 * t.yaw_rate) << v << " m/s, dt " << dt;
      EXPECT_NEAR(r.sideslip, t.sideslip, 0.1 * std::abs(t.sideslip)) << v << " m/s, dt " << dt;
    }
    const StepResponse r = step_steer(p, Model::raycast, 20.0, 0.02, dt),
                       t = step_steer(p, Model::tire, 20.0, 0.02, dt);
    EXPECT_NEAR(r.rise_time, t.rise_time, 0.1 * t.rise_time) << dt;
    EXPECT_NEAR(r.steady_yaw_rate, t.steady_yaw_rate, 0.1 * t.steady_yaw_rate) << dt;
  }
}

// The same manoeuvres at 0.5 ms and 1 ms agree within 0.5%. For the constant-steer
// runs that is the measured yaw rate (the gradient derived from it magnifies any
// difference by L / (K v^2) + 1: 15 at 10 m/s, 4.4 at 20 m/s).
TEST(SingleTrack, ResultsDoNotDependOnTheStepSize) {
  auto agree = [](double a, double b, const char* what) { EXPECT_NEAR(a, b, 0.005 * std::abs(b)) << what; };
  for (double v : {10.0, 15.0, 20.0, 25.0}) {
    const ConstantSteer fine = constant_steer(without_resistances(), Model::tire, v, 5e-4),
                        coarse = constant_steer(without_resistances(), Model::tire, v, 1e-3);
    agree(fine.yaw_rate, coarse.yaw_rate, "constant-steer yaw rate");
  }
  const StepResponse fine = step_steer(without_resistances(), Model::tire, 20.0, 0.02, 5e-4),
                     coarse = step_steer(without_resistances(), Model::tire, 20.0, 0.02, 1e-3);
  agree(fine.steady_yaw_rate, coarse.steady_yaw_rate, "steady yaw rate");
  agree(fine.rise_time, coarse.rise_time, "step-steer rise time");
  for (Model model : {Model::tire, Model::raycast}) {
    agree(peak_drive_power(VehicleParams{}, model, 5e-4), peak_drive_power(VehicleParams{}, model, 1e-3),
          "peak drive power");
    VehicleParams hard = without_resistances();
    hard.max_brake_force = 40000.0;
    agree(braking_deceleration(hard, model, 40000.0, 5e-4), braking_deceleration(hard, model, 40000.0, 1e-3),
          "braking deceleration");
  }
  EXPECT_LE(peak_drive_power(VehicleParams{}, Model::tire, 1e-3), VehicleParams{}.max_drive_power * 1.001);
}

TEST(VehicleParamsValidation, BadFieldsAreNamed) {
  VehicleParams p;
  p.mass = -1.0;
  try {
    validate(p, "car.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "mass");
    EXPECT_EQ(e.source(), "car.json");
  }
  p = VehicleParams{};
  p.cog_to_front = 3.0;
  EXPECT_THROW(validate(p, "car.json"), InputError);
  p = VehicleParams{};
  p.max_suspension_force = 6000.0;  // Bullet's default: too low for 1.65 t
  EXPECT_THROW(validate(p, "car.json"), InputError);
  // The field a bad parameter set is rejected for.
  auto rejected_field = [](const VehicleParams& bad) {
    try {
      validate(bad, "car.json");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  p = VehicleParams{};
  p.friction = 1.3;  // above 0.9 t / (2 h) = 1.215: it would tip before sliding
  EXPECT_EQ(rejected_field(p), "friction");
  p = VehicleParams{};
  p.mass = 1e-300;  // finite and positive, but the physics would turn it into NaN
  EXPECT_EQ(rejected_field(p), "mass");
  p = VehicleParams{};
  p.steer_dead_time = 0.0;  // zero is allowed here
  EXPECT_NO_THROW(validate(p, "car.json"));
  EXPECT_THROW(parse_model("bicycle", "test"), InputError);
}
