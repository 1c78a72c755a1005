#pragma once
// Internal: the two btRaycastVehicle variants. They share everything but the
// cornering law: the suspension's bump stops and anti-roll bars, the brake
// distribution (fixed split or EBD), the longitudinal force with ABS (or a
// wheel that locks and slides), the friction circle mu Fz per wheel, and one
// friction-use measure, |F| / (mu Fz) per wheel at the contact.
#include "calmride/vehicle/vehicle_params.hpp"

#include <btBulletDynamicsCommon.h>

#include <array>

namespace calmride::vehicle::internal {

// One wheel's contact in one step, in the road plane of its contact.
struct WheelContact {
  btVector3 forward, left;            // unit, along the road plane
  btVector3 rel;                      // contact point from the centre of mass, m
  double vx = 0.0, vy = 0.0;          // contact-point velocity along forward and left, m/s
  double normal_load = 0.0;           // N
  double max_force = 0.0;             // mu Fz, N
  double cornering_stiffness = 0.0;   // N/rad at this load
  double mass_x = 0.0, mass_y = 0.0;  // kg: the chassis' effective mass at the contact, along forward and left
};

class RecordingVehicle : public btRaycastVehicle {
 public:
  RecordingVehicle(const btVehicleTuning& tuning, btRigidBody* chassis, btVehicleRaycaster* raycaster,
                   const VehicleParams& params)
      : btRaycastVehicle(tuning, chassis, raycaster), params_(params) {}
  double friction_use(int wheel) const { return use_[static_cast<std::size_t>(wheel)]; }
  // The tire force last applied at the wheel's contact (N): longitudinal (+ forward) and lateral (+ left).
  double longitudinal_force(int wheel) const { return fx_[static_cast<std::size_t>(wheel)]; }
  double lateral_force(int wheel) const { return fy_[static_cast<std::size_t>(wheel)]; }
  bool locked(int wheel) const { return locked_[static_cast<std::size_t>(wheel)]; }  // braked beyond its grip, sliding
  // Unclamped suspension length (m): along the ray from the hard point to the contact,
  // less the radius (Bullet's own stops at full compression); Bullet's when not in contact.
  double suspension_length(int wheel) const;
  void set_total_brake(double newtons);  // the brake force of all four wheels, N; distributed each step
  void updateFriction(btScalar time_step) final;

 protected:
  // The model's cornering force (N, + left) for the wheel, before the friction circle.
  virtual double cornering_force(const WheelContact& contact, double dt) const = 0;

 private:
  // Bullet clamps the suspension at full compression (rest length - travel) with
  // nothing behind it: a wheel compressed further gets a bump stop's force. The
  // anti-roll bars move load from an axle's less to its more compressed wheel.
  // Both add to the wheels' normal loads. Called after Bullet's suspension impulses.
  void apply_bump_stops_and_anti_roll_bars(double dt);
  // The brake force (N) each wheel is asked for: the fixed front/rear split, or with
  // EBD in proportion to each wheel's friction capacity mu Fz.
  std::array<double, 4> brake_demands() const;
  WheelContact contact(int wheel) const;
  // The in-plane force (longitudinal, lateral; N) of one wheel for this step, inside its friction circle.
  std::array<double, 2> tire_force(const WheelContact& c, double drive, double brake, double dt, std::size_t k);

  VehicleParams params_;
  std::array<double, 4> use_{}, fx_{}, fy_{};
  std::array<bool, 4> locked_{};
  double total_brake_ = 0.0;  // N
};

// Bullet's bilateral side constraint on the contact velocity made compliant: the
// impulse that would stop the contact sideways, softened by the cornering
// stiffness so that a steady slip angle alpha gives -C alpha (a linear tire,
// solved implicitly: backward Euler in the contact velocity). Stiff limit: Bullet's rigid constraint.
class StockVehicle final : public RecordingVehicle {
 public:
  using RecordingVehicle::RecordingVehicle;

 protected:
  double cornering_force(const WheelContact& contact, double dt) const override;
};

// Slip-based tires: Fiala (brush) lateral force from the slip angle, explicit,
// capped so that no wheel reverses its sideways contact velocity within a step.
class TireVehicle final : public RecordingVehicle {
 public:
  using RecordingVehicle::RecordingVehicle;

 protected:
  double cornering_force(const WheelContact& contact, double dt) const override;
};

// Fiala lateral force (N) for slip angle tangent `tan_alpha`, cornering
// stiffness c (N/rad) and friction limit f_max = mu Fz; opposes positive slip.
double fiala_lateral_force(double tan_alpha, double c, double f_max);

}  // namespace calmride::vehicle::internal
