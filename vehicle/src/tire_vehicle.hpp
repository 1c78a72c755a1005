#pragma once
// Internal: the two btRaycastVehicle variants. Both record each wheel's
// friction use for sensing.
#include "calmride/vehicle/vehicle_params.hpp"

#include <btBulletDynamicsCommon.h>

#include <array>

namespace calmride::vehicle::internal {

class RecordingVehicle : public btRaycastVehicle {
 public:
  using btRaycastVehicle::btRaycastVehicle;
  double friction_use(int wheel) const { return use_[static_cast<std::size_t>(wheel)]; }

 protected:
  std::array<double, 4> use_{};
};

// Bullet's stock friction (bilateral side constraint, engine force as impulse);
// friction use is a vehicle-level figure (its per-wheel impulses are private).
class StockVehicle final : public RecordingVehicle {
 public:
  using RecordingVehicle::RecordingVehicle;
  void updateFriction(btScalar time_step) override;
};

// Slip-based tires: Fiala lateral force from the slip angle, longitudinal force
// from the drive and brake commands, both limited together by mu Fz. Unlike the
// stock model, the brake is a force (independent of the time step), it acts
// while engine force is applied, and no forward impulse is inflated when the
// side impulse happens to be zero (bullet3 PR #3220).
class TireVehicle final : public RecordingVehicle {
 public:
  TireVehicle(const btVehicleTuning& tuning, btRigidBody* chassis, btVehicleRaycaster* raycaster, const VehicleParams& params)
      : RecordingVehicle(tuning, chassis, raycaster), params_(params) {}
  void updateFriction(btScalar time_step) override;

 private:
  VehicleParams params_;
};

// Fiala lateral force (N) for slip angle tangent `tan_alpha`, cornering
// stiffness c (N/rad) and friction limit f_max = mu Fz; opposes positive slip.
double fiala_lateral_force(double tan_alpha, double c, double f_max);

}  // namespace calmride::vehicle::internal
