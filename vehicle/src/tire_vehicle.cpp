#include "tire_vehicle.hpp"

#include "calmride/core/constants.hpp"

#include <BulletDynamics/ConstraintSolver/btContactConstraint.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace calmride::vehicle::internal {

double fiala_lateral_force(double tan_alpha, double c, double f_max) {
  if (f_max <= 0.0) return 0.0;
  const double z = tan_alpha, sliding = 3.0 * f_max / c;
  if (std::abs(z) >= sliding) return -f_max * (z > 0.0 ? 1.0 : -1.0);
  return -c * z + c * c * std::abs(z) * z / (3.0 * f_max) - c * c * c * z * z * z / (27.0 * f_max * f_max);
}

namespace {

// Mass felt by an impulse along `dir` at `rel` from the centre of mass.
double effective_mass(const btRigidBody& body, const btVector3& rel, const btVector3& dir) {
  const btVector3 r = rel.cross(dir);
  return 1.0 / (body.getInvMass() + r.dot(body.getInvInertiaTensorWorld() * r));
}

// A wheel's contact frame: unit forward and left directions in the road plane.
struct ContactFrame {
  btVector3 forward, left;
};
ContactFrame contact_frame(const btWheelInfo& w, int right_axis) {
  const btVector3& n = w.m_raycastInfo.m_contactNormalWS;
  btVector3 right = -w.m_worldTransform.getBasis().getColumn(right_axis);  // Bullet's axle points right here
  right -= n * right.dot(n);
  right.normalize();
  return {n.cross(right), -right};
}

}  // namespace

void RecordingVehicle::apply_bump_stops(btScalar time_step) {
  btRigidBody* body = getRigidBody();
  for (int i = 0; i < getNumWheels(); ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    if (!w.m_raycastInfo.m_isInContact) continue;
    // Unclamped suspension length: along the ray from the hard point to the contact, less the radius.
    const double length = (w.m_raycastInfo.m_contactPointWS - w.m_raycastInfo.m_hardPointWS).dot(w.m_raycastInfo.m_wheelDirectionWS) -
                          w.m_wheelsRadius;
    const double full_compression = params_.suspension_rest_length - params_.suspension_travel;
    if (length >= full_compression) continue;
    const double force = params_.bump_stop_stiffness * (full_compression - length);
    w.m_wheelsSuspensionForce += btScalar(force);
    body->applyImpulse(w.m_raycastInfo.m_contactNormalWS * btScalar(force * time_step),
                       w.m_raycastInfo.m_contactPointWS - body->getCenterOfMassPosition());
  }
}

double RecordingVehicle::braking_force(const btWheelInfo& w, const btVector3& rel, const btVector3& forward, double vx, double dt) const {
  if (w.m_brake <= 0.0) return 0.0;
  return std::min(static_cast<double>(w.m_brake), effective_mass(*getRigidBody(), rel, forward) * std::abs(vx) / dt);
}

void StockVehicle::updateFriction(btScalar time_step) {
  apply_bump_stops(time_step);
  btRigidBody* body = getRigidBody();
  const double dt = time_step;
  const int n = getNumWheels();
  std::array<ContactFrame, 4> frame;
  std::array<double, 4> side{}, longitudinal{};  // impulses, N s
  // All impulses from the same velocities first (as Bullet does), then applied.
  for (int i = 0; i < n; ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    const std::size_t k = static_cast<std::size_t>(i);
    use_[k] = 0.0;
    w.m_skidInfo = 1.0;
    if (!w.m_raycastInfo.m_isInContact) continue;
    frame[k] = contact_frame(w, getRightAxis());
    const btVector3& contact = w.m_raycastInfo.m_contactPointWS;
    btScalar impulse = 0.0;
    resolveSingleBilateral(*body, contact, *static_cast<btRigidBody*>(w.m_raycastInfo.m_groundObject), contact, 0.0,
                           frame[k].left, impulse, time_step);
    side[k] = impulse;
    const btVector3 rel = contact - body->getCenterOfMassPosition();
    const double vx = body->getVelocityInLocalPoint(rel).dot(frame[k].forward);
    const double braking = braking_force(w, rel, frame[k].forward, vx, dt);
    longitudinal[k] = (w.m_engineForce - (vx > 0.0 ? braking : -braking)) * dt;
    const double limit = w.m_wheelsSuspensionForce * w.m_frictionSlip * dt, total = std::hypot(longitudinal[k], side[k]);
    const double scale = total > limit && total > 0.0 ? limit / total : 1.0;
    longitudinal[k] *= scale, side[k] *= scale;
    w.m_skidInfo = btScalar(scale);
  }
  // Friction use is reported for the vehicle: the resultant tire force against mu
  // times the total load. The side constraint shares force between the wheels by
  // their contact velocities, not their loads, so a light wheel saturates early and
  // its own figure would judge the constraint rather than the plan (docs/TRACKING.md).
  btVector3 resultant(0, 0, 0);
  double capacity = 0.0;
  for (int i = 0; i < n; ++i) {
    const btWheelInfo& w = m_wheelInfo[i];
    const std::size_t k = static_cast<std::size_t>(i);
    if (!w.m_raycastInfo.m_isInContact) continue;
    resultant += frame[k].forward * btScalar(longitudinal[k]) + frame[k].left * btScalar(side[k]);
    capacity += w.m_wheelsSuspensionForce * w.m_frictionSlip * dt;
  }
  for (int i = 0; i < n; ++i)
    use_[static_cast<std::size_t>(i)] =
        m_wheelInfo[i].m_raycastInfo.m_isInContact && capacity > 0.0 ? std::min(1.0, resultant.length() / capacity) : 0.0;

  const btVector3 up = body->getWorldTransform().getBasis().getColumn(getUpAxis());
  for (int i = 0; i < n; ++i) {
    const btWheelInfo& w = m_wheelInfo[i];
    const std::size_t k = static_cast<std::size_t>(i);
    if (!w.m_raycastInfo.m_isInContact) continue;
    const btVector3 rel = w.m_raycastInfo.m_contactPointWS - body->getCenterOfMassPosition();
    body->applyImpulse(frame[k].forward * btScalar(longitudinal[k]), rel);
    // Roll influence < 1 lowers the side force's lever arm towards the centre of mass.
    const btVector3 side_rel = rel - up * (up.dot(rel) * (1.0 - w.m_rollInfluence));
    body->applyImpulse(frame[k].left * btScalar(side[k]), side_rel);
  }
}

void TireVehicle::updateFriction(btScalar time_step) {
  apply_bump_stops(time_step);
  btRigidBody* body = getRigidBody();
  const double dt = time_step;
  for (int i = 0; i < getNumWheels(); ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    use_[static_cast<std::size_t>(i)] = 0.0;
    w.m_skidInfo = 1.0;
    if (!w.m_raycastInfo.m_isInContact) continue;
    const ContactFrame f = contact_frame(w, getRightAxis());
    const btVector3 rel = w.m_raycastInfo.m_contactPointWS - body->getCenterOfMassPosition();
    const btVector3 velocity = body->getVelocityInLocalPoint(rel);
    const double vx = velocity.dot(f.forward), vy = velocity.dot(f.left);
    const double fz = w.m_wheelsSuspensionForce, f_max = w.m_frictionSlip * fz;  // the road's mu under this wheel
    const bool front = w.m_bIsFrontWheel;
    // Cornering stiffness proportional to the load (a constant cornering coefficient),
    // nominal at the static wheel load: load transfer then shifts force between the
    // wheels of an axle instead of saturating the unloaded one first.
    const double g = core::kGravity, static_load = params_.mass * g * (front ? params_.cog_to_rear() : params_.cog_to_front) / (2.0 * params_.wheelbase);
    const double c = (front ? params_.cornering_stiffness_front : params_.cornering_stiffness_rear) * std::max(fz, 0.0) / static_load;

    // Lateral: slip angle from the contact velocity (speed floor keeps it defined at rest),
    // capped so that no wheel reverses its contact velocity within one step (no creep).
    double fy = fiala_lateral_force(vy / std::max(std::abs(vx), 1.0), c, f_max);
    const double stop_lateral = effective_mass(*body, rel, f.left) * std::abs(vy) / dt;
    fy = std::clamp(fy, -stop_lateral, stop_lateral);
    // Longitudinal: drive force, and the brake opposing the rolling direction.
    const double braking = braking_force(w, rel, f.forward, vx, dt);
    const double fx = w.m_engineForce - (vx > 0.0 ? braking : -braking);
    // Combined slip: the resultant stays inside the friction circle.
    const double total = std::hypot(fx, fy);
    const double scale = total > f_max && total > 0.0 ? f_max / total : 1.0;
    use_[static_cast<std::size_t>(i)] = f_max > 0.0 ? std::min(1.0, total / f_max) : 0.0;
    w.m_skidInfo = btScalar(scale);
    body->applyImpulse((f.forward * btScalar(fx * scale) + f.left * btScalar(fy * scale)) * btScalar(dt), rel);
  }
}

}  // namespace calmride::vehicle::internal
