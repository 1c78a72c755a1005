#pragma once
// Internal: the two btRaycastVehicle variants. Both add a bump stop to Bullet's
// suspension, limit every wheel's tire force to mu Fz, and record each wheel's
// friction use for sensing.
#include "calmride/vehicle/vehicle_params.hpp"

#include <btBulletDynamicsCommon.h>

#include <array>

namespace calmride::vehicle::internal {

class RecordingVehicle : public btRaycastVehicle {
 public:
  RecordingVehicle(const btVehicleTuning& tuning, btRigidBody* chassis, btVehicleRaycaster* raycaster, const VehicleParams& params)
      : btRaycastVehicle(tuning, chassis, raycaster), params_(params) {}
  double friction_use(int wheel) const { return use_[static_cast<std::size_t>(wheel)]; }

 protected:
  // Bullet clamps the suspension at full compression (rest length - travel), so its
  // spring force tops out at stiffness x travel with nothing behind it: a wheel
  // compressed further gets the bump stop's force too, added to its normal load.
  // Called first in each friction step (after Bullet's suspension impulses).
  void apply_bump_stops(btScalar time_step);
  // The braking force (N) on a wheel rolling at vx: the brake, but never more than
  // stops the wheel's contact point within the step (no reversal at low speed).
  double braking_force(const btWheelInfo& wheel, const btVector3& rel, const btVector3& forward, double vx, double dt) const;

  VehicleParams params_;
  std::array<double, 4> use_{};
};

// Bullet's stock lateral behaviour (a bilateral side constraint per wheel solved
// on the contact velocity, with roll influence), with the longitudinal force made
// physical: drive and brake act together as forces, and each wheel's resultant
// is limited to mu Fz (Bullet counts the forward impulse at half weight and
// scales only when the side impulse is non-zero, so it brakes at up to 2 mu g).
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
  using RecordingVehicle::RecordingVehicle;
  void updateFriction(btScalar time_step) override;
};

// Fiala lateral force (N) for slip angle tangent `tan_alpha`, cornering
// stiffness c (N/rad) and friction limit f_max = mu Fz; opposes positive slip.
double fiala_lateral_force(double tan_alpha, double c, double f_max);

}  // namespace calmride::vehicle::internal
