// Vehicle physics against physics laws, for both models.
#include "calmride/core/input_error.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace calmride;
using namespace calmride::vehicle;

namespace {

class VehiclePhysics : public ::testing::TestWithParam<Model> {};

// World-frame planar velocity.
Eigen::Vector2d velocity(const State& s) {
  const double c = std::cos(s.heading), n = std::sin(s.heading);
  return {s.speed * c - s.lateral_speed * n, s.speed * n + s.lateral_speed * c};
}

// Holds speed near `v` with the drive force (and feedforward on the resistances).
Command hold_speed(const Vehicle& car, double v, double steer) {
  Command c;
  c.steer = steer;
  c.drive_force = std::max(0.0, 3000.0 * (v - car.state().speed) + car.params().resistance(v));
  return c;
}

}  // namespace

TEST_P(VehiclePhysics, AtRestOnAFlatRoadItDoesNotCreep) {
  Vehicle car(VehicleParams{}, GetParam(), 1e-3, 5.0, -3.0, 0.7, 0.0);
  for (int i = 0; i < 1000; ++i) car.step({});  // settle the suspension
  const Eigen::Vector3d settled = car.state().position;
  for (int i = 0; i < 5000; ++i) car.step({});
  EXPECT_LT((car.state().position - settled).head<2>().norm(), 1e-3);
  EXPECT_NEAR(car.state().position.z(), VehicleParams{}.cog_height, 0.02);
  EXPECT_NEAR(car.state().heading, 0.7, 1e-6);
  for (const WheelState& w : car.wheels()) {
    EXPECT_TRUE(w.in_contact);
    EXPECT_GT(w.normal_load, 3000.0);
  }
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

TEST_P(VehiclePhysics, MaximumCombinedAccelerationIsAboutMuG) {
  const VehicleParams p;
  Vehicle car(p, GetParam(), 1e-3, 0.0, 0.0, 0.0, 15.0);
  double peak = 0.0;
  Eigen::Vector2d last = velocity(car.state());
  for (int i = 1; i <= 4000; ++i) {
    car.step(hold_speed(car, 15.0, 0.35));  // far more steering than the tires can carry
    if (i % 100 == 0) {  // 0.1 s windows: the contact impulses are spiky step by step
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

TEST(TireModel, StockModelIsNeutralSteer) {
  const VehicleParams p;
  Vehicle car(p, Model::raycast, 1e-3, 0.0, 0.0, 0.0, 10.0);
  for (int i = 0; i < 8000; ++i) car.step(hold_speed(car, 10.0, 0.06));
  const double radius = car.state().speed / car.state().yaw_rate;
  EXPECT_NEAR(0.06, p.wheelbase / radius, 0.002);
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
  p = VehicleParams{};
  p.steer_dead_time = 0.0;  // zero is allowed here
  EXPECT_NO_THROW(validate(p, "car.json"));
  EXPECT_THROW(parse_model("bicycle", "test"), InputError);
}
