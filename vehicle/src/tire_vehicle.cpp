#include "tire_vehicle.hpp"

#include "calmride/core/constants.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::vehicle::internal {

double fiala_lateral_force(double tan_alpha, double c, double f_max) {
  if (f_max <= 0.0) return 0.0;
  const double z = tan_alpha, sliding = 3.0 * f_max / c;
  if (std::abs(z) >= sliding) return -f_max * (z > 0.0 ? 1.0 : -1.0);
  return -c * z + c * c * std::abs(z) * z / (3.0 * f_max) - c * c * c * z * z * z / (27.0 * f_max * f_max);
}

void StockVehicle::updateFriction(btScalar time_step) {
  // Bullet keeps its per-wheel impulses private: measure the horizontal
  // velocity change the friction step causes, i.e. the total tire force, and
  // report it against mu times the total normal load (a vehicle-level figure).
  btRigidBody* body = getRigidBody();
  const btVector3 before = body->getLinearVelocity();
  btRaycastVehicle::updateFriction(time_step);
  btVector3 change = body->getLinearVelocity() - before;
  change.setZ(0);
  double load = 0.0, mu = 0.0;
  for (int i = 0; i < getNumWheels(); ++i)
    if (getWheelInfo(i).m_raycastInfo.m_isInContact) load += getWheelInfo(i).m_wheelsSuspensionForce, mu = getWheelInfo(i).m_frictionSlip;
  const double use = load > 0.0 ? std::min(1.0, change.length() / time_step / body->getInvMass() / (mu * load)) : 0.0;
  for (int i = 0; i < getNumWheels(); ++i) use_[static_cast<std::size_t>(i)] = getWheelInfo(i).m_raycastInfo.m_isInContact ? use : 0.0;
}

void TireVehicle::updateFriction(btScalar time_step) {
  btRigidBody* body = getRigidBody();
  const double dt = time_step;
  const double inv_mass = body->getInvMass();
  const btMatrix3x3& inv_inertia = body->getInvInertiaTensorWorld();
  // Mass felt by an impulse along `dir` at `rel`: caps forces so that no wheel
  // reverses its contact velocity within one step (stable at low speed, no creep).
  auto effective_mass = [&](const btVector3& rel, const btVector3& dir) {
    const btVector3 r = rel.cross(dir);
    return 1.0 / (inv_mass + r.dot(inv_inertia * r));
  };
  for (int i = 0; i < getNumWheels(); ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    use_[static_cast<std::size_t>(i)] = 0.0;
    w.m_skidInfo = 1.0;
    if (!w.m_raycastInfo.m_isInContact) continue;
    const btVector3& n = w.m_raycastInfo.m_contactNormalWS;
    btVector3 right = -w.m_worldTransform.getBasis().getColumn(getRightAxis());  // Bullet's axle points right here
    right -= n * right.dot(n);
    right.normalize();
    const btVector3 forward = n.cross(right), left = -right;
    const btVector3 rel = w.m_raycastInfo.m_contactPointWS - body->getCenterOfMassPosition();
    const btVector3 velocity = body->getVelocityInLocalPoint(rel);
    const double vx = velocity.dot(forward), vy = velocity.dot(left);
    const double fz = w.m_wheelsSuspensionForce, f_max = params_.friction * fz;
    const bool front = w.m_bIsFrontWheel;
    // Cornering stiffness proportional to the load (a constant cornering coefficient),
    // nominal at the static wheel load: load transfer then shifts force between the
    // wheels of an axle instead of saturating the unloaded one first.
    const double g = core::kGravity, static_load = params_.mass * g * (front ? params_.cog_to_rear() : params_.cog_to_front) / (2.0 * params_.wheelbase);
    const double c = (front ? params_.cornering_stiffness_front : params_.cornering_stiffness_rear) * std::max(fz, 0.0) / static_load;

    // Lateral: slip angle from the contact velocity (speed floor keeps it defined at rest).
    double fy = fiala_lateral_force(vy / std::max(std::abs(vx), 1.0), c, f_max);
    const double stop_lateral = effective_mass(rel, left) * std::abs(vy) / dt;
    fy = std::clamp(fy, -stop_lateral, stop_lateral);
    // Longitudinal: drive force, and the brake opposing the rolling direction (never reversing it).
    const double stop_longitudinal = effective_mass(rel, forward) * std::abs(vx) / dt;
    const double braking = std::min(static_cast<double>(w.m_brake), stop_longitudinal);
    const double fx = w.m_engineForce - (vx > 0.0 ? braking : -braking);
    // Combined slip: the resultant stays inside the friction circle.
    const double total = std::hypot(fx, fy);
    const double scale = total > f_max && total > 0.0 ? f_max / total : 1.0;
    use_[static_cast<std::size_t>(i)] = f_max > 0.0 ? std::min(1.0, total / f_max) : 0.0;
    w.m_skidInfo = btScalar(scale);
    body->applyImpulse((forward * btScalar(fx * scale) + left * btScalar(fy * scale)) * btScalar(dt), rel);
  }
}

}  // namespace calmride::vehicle::internal
