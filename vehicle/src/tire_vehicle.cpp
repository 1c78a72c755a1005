#include "tire_vehicle.hpp"

#include "calmride/core/constants.hpp"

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

// The speed below which slip angles are taken at this speed instead (m/s): keeps them defined at rest.
constexpr double kSlipSpeedFloor = 1.0;

}  // namespace

void RecordingVehicle::set_total_brake(double newtons) { total_brake_ = newtons; }

double RecordingVehicle::suspension_length(int wheel) const {
  const btWheelInfo::RaycastInfo& ray = m_wheelInfo[wheel].m_raycastInfo;
  if (!ray.m_isInContact) return ray.m_suspensionLength;
  return (ray.m_contactPointWS - ray.m_hardPointWS).dot(ray.m_wheelDirectionWS) - m_wheelInfo[wheel].m_wheelsRadius;
}

void RecordingVehicle::apply_bump_stops_and_anti_roll_bars(double dt) {
  btRigidBody* body = getRigidBody();
  std::array<double, 4> compression{}, extra{};  // m from rest; N added to the normal load
  const double full_compression = params_.suspension_rest_length - params_.suspension_travel;
  for (int i = 0; i < getNumWheels(); ++i) {
    if (!m_wheelInfo[i].m_raycastInfo.m_isInContact) continue;
    const double length = suspension_length(i);
    const std::size_t k = static_cast<std::size_t>(i);
    compression[k] = params_.suspension_rest_length - length;
    if (length < full_compression) extra[k] = params_.bump_stop_stiffness * (full_compression - length);
  }
  const double bar[2] = {params_.anti_roll_stiffness_front, params_.anti_roll_stiffness_rear};
  for (std::size_t axle = 0; axle < 2; ++axle) {
    const std::size_t l = 2 * axle, r = l + 1;  // left, right wheel
    if (!m_wheelInfo[int(l)].m_raycastInfo.m_isInContact || !m_wheelInfo[int(r)].m_raycastInfo.m_isInContact) continue;
    // Load moved from the right to the left wheel (N); at most all a wheel carries (it lifts).
    const double load_l = m_wheelInfo[int(l)].m_wheelsSuspensionForce + extra[l],
                 load_r = m_wheelInfo[int(r)].m_wheelsSuspensionForce + extra[r];
    const double transfer = std::clamp(bar[axle] * (compression[l] - compression[r]), -load_l, load_r);
    extra[l] += transfer, extra[r] -= transfer;
  }
  for (int i = 0; i < getNumWheels(); ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    const double force = extra[static_cast<std::size_t>(i)];
    if (!w.m_raycastInfo.m_isInContact || force == 0.0) continue;
    w.m_wheelsSuspensionForce += btScalar(force);
    body->applyImpulse(w.m_raycastInfo.m_contactNormalWS * btScalar(force * dt),
                       w.m_raycastInfo.m_contactPointWS - body->getCenterOfMassPosition());
  }
}

std::array<double, 4> RecordingVehicle::brake_demands() const {
  std::array<double, 4> out{};
  if (params_.brake_force_distribution) {
    std::array<double, 4> capacity{};
    double total = 0.0;
    for (int i = 0; i < getNumWheels(); ++i) {
      const btWheelInfo& w = m_wheelInfo[i];
      if (w.m_raycastInfo.m_isInContact)
        capacity[static_cast<std::size_t>(i)] = w.m_frictionSlip * std::max(0.0, double(w.m_wheelsSuspensionForce));
      total += capacity[static_cast<std::size_t>(i)];
    }
    if (total > 0.0)
      for (std::size_t k = 0; k < 4; ++k) out[k] = total_brake_ * capacity[k] / total;
    return out;
  }
  for (std::size_t k = 0; k < 4; ++k)
    out[k] = total_brake_ * (k < 2 ? params_.front_brake_share : 1.0 - params_.front_brake_share) / 2.0;
  return out;
}

WheelContact RecordingVehicle::contact(int wheel) const {
  const btWheelInfo& w = m_wheelInfo[wheel];
  const btRigidBody& body = *getRigidBody();
  WheelContact c;
  const btVector3& n = w.m_raycastInfo.m_contactNormalWS;
  btVector3 right = -w.m_worldTransform.getBasis().getColumn(getRightAxis());  // Bullet's axle points right here
  right -= n * right.dot(n);
  right.normalize();
  c.forward = n.cross(right), c.left = -right;
  c.rel = w.m_raycastInfo.m_contactPointWS - body.getCenterOfMassPosition();
  const btVector3 velocity = body.getVelocityInLocalPoint(c.rel);
  c.vx = velocity.dot(c.forward), c.vy = velocity.dot(c.left);
  c.normal_load = std::max(0.0, double(w.m_wheelsSuspensionForce));
  c.max_force = w.m_frictionSlip * c.normal_load;  // the road's mu under this wheel
  // Cornering stiffness proportional to the load (a constant cornering coefficient),
  // nominal at the static wheel load: load transfer then shifts force between the
  // wheels of an axle instead of saturating the unloaded one first.
  const bool front = w.m_bIsFrontWheel;
  const double static_load = params_.mass * core::kGravity * (front ? params_.cog_to_rear() : params_.cog_to_front) /
                             (2.0 * params_.wheelbase);
  c.cornering_stiffness =
      (front ? params_.cornering_stiffness_front : params_.cornering_stiffness_rear) * c.normal_load / static_load;
  c.mass_x = effective_mass(body, c.rel, c.forward), c.mass_y = effective_mass(body, c.rel, c.left);
  return c;
}

std::array<double, 2> RecordingVehicle::tire_force(const WheelContact& c, double drive, double brake, double dt,
                                                   std::size_t k) {
  const double f_max = c.max_force;
  if (f_max <= 0.0) return {0.0, 0.0};
  // The brake opposes the rolling direction and never reverses the contact within the step.
  const double braking = std::min(brake, c.mass_x * std::abs(c.vx) / dt);
  double fx = drive - (c.vx > 0.0 ? braking : -braking);
  double fy = std::clamp(cornering_force(c, dt), -f_max, f_max);
  const double demand = std::hypot(fx, fy);
  locked_[k] = false;
  if (demand > f_max) {
    if (braking > drive && params_.anti_lock_brakes) {
      // ABS holds the wheel at its slip target: the brake gets what cornering leaves.
      const double available = std::sqrt(std::max(0.0, f_max * f_max - fy * fy));
      fx = std::clamp(fx, -available, available);
    } else if (braking > drive && std::hypot(c.vx, c.vy) > 0.0) {
      // The brake torque exceeds what the tire can transmit: the wheel locks and slides against its contact velocity.
      const double speed = std::hypot(c.vx, c.vy);
      fx = std::clamp(-f_max * c.vx / speed, -c.mass_x * std::abs(c.vx) / dt, c.mass_x * std::abs(c.vx) / dt);
      fy = std::clamp(-f_max * c.vy / speed, -c.mass_y * std::abs(c.vy) / dt, c.mass_y * std::abs(c.vy) / dt);
      locked_[k] = true;
    } else {
      fx *= f_max / demand, fy *= f_max / demand;  // driven: the resultant at the friction circle
    }
  }
  return {fx, fy};
}

void RecordingVehicle::updateFriction(btScalar time_step) {
  const double dt = time_step;
  apply_bump_stops_and_anti_roll_bars(dt);
  const std::array<double, 4> brake = brake_demands();
  btRigidBody* body = getRigidBody();
  // Wheel by wheel, each from the velocities the previous ones left (Gauss-Seidel):
  // brakes that each could stop the car alone do not overshoot together at rest.
  for (int i = 0; i < getNumWheels(); ++i) {
    btWheelInfo& w = m_wheelInfo[i];
    const std::size_t k = static_cast<std::size_t>(i);
    use_[k] = fx_[k] = fy_[k] = 0.0;
    locked_[k] = false;
    w.m_skidInfo = 1.0;
    if (!w.m_raycastInfo.m_isInContact) continue;
    const WheelContact c = contact(i);
    const auto [fx, fy] = tire_force(c, w.m_engineForce, brake[k], dt, k);
    fx_[k] = fx, fy_[k] = fy;
    use_[k] = c.max_force > 0.0 ? std::min(1.0, std::hypot(fx, fy) / c.max_force) : 0.0;
    w.m_skidInfo = btScalar(1.0 - use_[k]);
    body->applyImpulse((c.forward * btScalar(fx) + c.left * btScalar(fy)) * btScalar(dt), c.rel);
  }
}

double StockVehicle::cornering_force(const WheelContact& c, double dt) const {
  if (c.cornering_stiffness <= 0.0) return 0.0;
  // The tire's secant stiffness at the current slip: its Fiala force over the slip
  // angle tangent (C itself at zero slip), so the compliance softens as a real tyre's does.
  const double speed = std::max(std::abs(c.vx), kSlipSpeedFloor), tan_alpha = c.vy / speed;
  const double stiffness =
      std::abs(tan_alpha) > 1e-9
          ? std::abs(fiala_lateral_force(tan_alpha, c.cornering_stiffness, c.max_force) / tan_alpha)
          : c.cornering_stiffness;
  // Impulse P with F = -C vy' / |vx| on the sideways velocity after it, vy' = vy + P / m_y:
  // P = -vy / (|vx| / (C dt) + 1 / m_y). C -> infinity is Bullet's rigid constraint.
  const double compliance = speed / (std::max(stiffness, 1e-9) * dt);  // 1/kg
  return -c.vy / (compliance + 1.0 / c.mass_y) / dt;
}

double TireVehicle::cornering_force(const WheelContact& c, double dt) const {
  const double fy =
      fiala_lateral_force(c.vy / std::max(std::abs(c.vx), kSlipSpeedFloor), c.cornering_stiffness, c.max_force);
  const double stop = c.mass_y * std::abs(c.vy) / dt;  // no reversal of the sideways contact velocity within the step
  return std::clamp(fy, -stop, stop);
}

}  // namespace calmride::vehicle::internal
