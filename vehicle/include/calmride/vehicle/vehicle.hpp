#pragma once
// A car on the road (flat, or the route's 3D surface), simulated with Bullet (double precision) at a fixed
// step: a btRaycastVehicle whose tires are Bullet's side constraint made
// compliant (`raycast`) or explicit Fiala forces (`tire`), with ABS, EBD,
// anti-roll bars and Ackermann steering. Actuators (steering, drive,
// brake) follow their commands through limits, first-order lags and dead times.
// World frame x east, y north, z up; vehicle frame x forward, y left, z up.
#include "calmride/scenarios/surface.hpp"
#include "calmride/core/enum_names.hpp"
#include "calmride/vehicle/vehicle_params.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <memory>
#include <string>

namespace calmride::vehicle {

enum class Model { raycast, tire };
inline constexpr std::array<core::EnumName<Model>, 2> model_names{{{"raycast", Model::raycast}, {"tire", Model::tire}}};
Model parse_model(const std::string& text, const std::string& source);  // "raycast" | "tire", else InputError
const char* to_string(Model model);

// Actuator targets.
struct Command {
  double steer = 0.0;        // rad at the road wheels, positive left
  double drive_force = 0.0;  // N at the wheels, >= 0
  double brake_force = 0.0;  // N total, >= 0
};

struct State {
  double t = 0.0;                                 // s
  Eigen::Vector3d position;                       // m, centre of mass
  double heading = 0.0, roll = 0.0, pitch = 0.0;  // rad (yaw about z, roll about x, pitch about y)
  double speed = 0.0;                             // m/s, forward (vehicle x)
  double lateral_speed = 0.0;                     // m/s, vehicle y
  double vertical_speed = 0.0;                    // m/s, world z
  double ax = 0.0, ay = 0.0;  // m/s^2, chassis frame, gravity removed (from the change of velocity over the last step)
  Eigen::Vector3d specific_force =
      Eigen::Vector3d::Zero();                  // m/s^2, chassis frame, gravity included (an accelerometer's reading)
  double yaw_rate = 0.0;                        // rad/s
  double steer = 0.0;                           // rad, actual road-wheel angle
  double drive_force = 0.0, brake_force = 0.0;  // N, actual
};

struct WheelState {
  Eigen::Vector3d position;        // m, wheel centre
  Eigen::Quaterniond orientation;  // includes steering and rolling
  double normal_load = 0.0;        // N
  // The tire force at the contact, in its road plane (N): + forward, + left.
  double longitudinal_force = 0.0, lateral_force = 0.0;
  // Friction use, the same for every model: |tire force| / (mu Fz) of this wheel, 0..1.
  double friction_use = 0.0;
  double suspension_length = 0.0;  // m, unclamped (below rest length - travel: on the bump stop)
  bool in_contact = false;
  bool locked = false;  // braked beyond its grip (no ABS): sliding
};

class Vehicle {
 public:
  // Starts at rest-height on the road at (x, y) with `heading` and forward
  // `speed` (horizontal). `surface`: the road's 3D surface; null: flat z = 0.
  Vehicle(const VehicleParams& params, Model model, double physics_dt, double x, double y, double heading, double speed,
          std::shared_ptr<const scenarios::RoadSurface> surface = nullptr);
  ~Vehicle();
  Vehicle(const Vehicle&) = delete;
  Vehicle& operator=(const Vehicle&) = delete;

  void step(const Command& command);  // advances one physics step
  // The road's friction coefficient under each wheel (front left, front right,
  // rear left, rear right) from the next step on; initially params.friction.
  void set_road_friction(const std::array<double, 4>& mu);
  // A force on the centre of mass (N, world frame, e.g. a wind gust) on every step until changed.
  void set_external_force(const Eigen::Vector3d& force);
  double dt() const;
  const State& state() const;
  std::array<WheelState, 4> wheels() const;  // front left, front right, rear left, rear right
  const VehicleParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace calmride::vehicle
