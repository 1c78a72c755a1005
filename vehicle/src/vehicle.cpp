#include "calmride/vehicle/vehicle.hpp"

#include "calmride/core/enum_names.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"
#include "tire_vehicle.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <deque>

namespace calmride::vehicle {
namespace {
using core::kGravity;

// First-order lag with dead time and an optional rate limit, discretised exactly
// for a target held over each step (so the response does not depend on dt).
class Actuator {
 public:
  Actuator(double dt, double time_constant, double dead_time, double rate_limit, double initial)
      : dt_(dt),
        decay_(1.0 - std::exp(-dt / time_constant)),
        rate_(rate_limit),
        value_(initial),
        delay_(static_cast<std::size_t>(std::lround(dead_time / dt)), initial) {}
  double update(double target) {
    if (!delay_.empty()) {
      delay_.push_back(target);
      target = delay_.front();
      delay_.pop_front();
    }
    double change = (target - value_) * decay_;
    if (rate_ > 0.0) change = std::clamp(change, -rate_ * dt_, rate_ * dt_);
    value_ += change;
    return value_;
  }
  double value() const { return value_; }

 private:
  double dt_, decay_, rate_, value_;
  std::deque<double> delay_;
};

// Wheel rays against the road in closed form: the flat road z = 0, or the
// route's surface (height and normal from RoadSurface, the ray crossing its
// tangent plane). Bullet's default raycaster walks the
// broadphase and convex-casts every shape (the chassis box included) for each
// wheel and step, which dominated the simulation's cost.
class RoadRaycaster final : public btVehicleRaycaster {
 public:
  RoadRaycaster(btRigidBody* road, std::shared_ptr<const scenarios::RoadSurface> surface)
      : road_(road), surface_(std::move(surface)) {
    if (surface_ && surface_->flat()) surface_.reset();
  }
  void* castRay(const btVector3& from, const btVector3& to, btVehicleRaycasterResult& result) override {
    if (!surface_) {
      if (!(from.z() >= 0.0 && to.z() < 0.0)) return nullptr;
      const btScalar fraction = from.z() / (from.z() - to.z());
      result.m_hitPointInWorld = from.lerp(to, fraction);
      result.m_hitNormalInWorld = btVector3(0, 0, 1);
      result.m_distFraction = fraction;
      return road_;
    }
    // The crossing with the road's tangent plane at the ray's top point: the
    // ray is near vertical, so its foot moves a few cm sideways and the error
    // is second order in that (below a micrometre on any road curvature).
    const btVector3 d = to - from;
    const scenarios::RoadSurface::Contact c = surface_->at(from.x(), from.y(), hint_);
    // Height above the plane falls along the ray at d_z - grad(h) . d_xy, with grad(h) = -n_xy / n_z.
    const double fall = d.z() + (c.normal.x() * d.x() + c.normal.y() * d.y()) / c.normal.z();
    if (fall >= 0.0) return nullptr;  // the ray does not descend through the road
    const double f = (from.z() - c.z) / -fall;
    if (!(f >= 0.0 && f <= 1.0)) return nullptr;
    result.m_hitPointInWorld = from + d * btScalar(f);
    result.m_hitNormalInWorld = btVector3(c.normal.x(), c.normal.y(), c.normal.z());
    result.m_distFraction = btScalar(f);
    return road_;
  }

 private:
  btRigidBody* road_;
  std::shared_ptr<const scenarios::RoadSurface> surface_;  // null: flat
  std::size_t hint_ = static_cast<std::size_t>(-1);        // centre-line segment of the last query
};
}  // namespace

Model parse_model(const std::string& text, const std::string& source) {
  return core::parse_enum(model_names, text, source, "model");
}
const char* to_string(Model model) { return core::enum_name(model_names, model); }

struct Vehicle::Impl {
  VehicleParams p;
  Model model;
  double dt;
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  btStaticPlaneShape ground_shape{btVector3(0, 0, 1), 0};
  std::unique_ptr<btRigidBody> ground;
  btBoxShape body_shape;
  btCompoundShape chassis_shape;
  std::unique_ptr<btRigidBody> chassis;
  std::unique_ptr<RoadRaycaster> raycaster;
  std::unique_ptr<internal::RecordingVehicle> car;
  Eigen::Vector3d external_force = Eigen::Vector3d::Zero();  // N, world
  Actuator steer, drive, brake;
  State state;
  btVector3 last_velocity;
  double delivered_drive = 0.0;  // N, after the lag and the force and power limits

  Impl(const VehicleParams& params, Model m, double step, double x, double y, double heading, double speed,
       std::shared_ptr<const scenarios::RoadSurface> surface)
      : p(params),
        model(m),
        dt(step),
        body_shape(btVector3(btScalar(params.body_length / 2.0), btScalar(params.body_width / 2.0), btScalar(0.5))),
        steer(step, params.steer_time_constant, params.steer_dead_time, params.max_steer_rate, 0.0),
        drive(step, params.drive_time_constant, params.drive_dead_time, 0.0, 0.0),
        brake(step, params.drive_time_constant, params.drive_dead_time, 0.0, 0.0) {
    validate(p, "vehicle parameters");
    add_ground();
    add_chassis(x, y, heading, speed, surface.get());
    add_car(std::move(surface));
    last_velocity = chassis->getLinearVelocity();
    update_state();
  }

  // The world and the flat ground body (the road itself is the raycaster's surface).
  void add_ground() {
    world.setGravity(btVector3(0, 0, btScalar(-kGravity)));
    world.setForceUpdateAllAabbs(false);  // nothing collides through the broadphase
    btRigidBody::btRigidBodyConstructionInfo ground_info(0.0, nullptr, &ground_shape);
    ground = std::make_unique<btRigidBody>(ground_info);
    ground->setFriction(btScalar(p.friction));
    world.addRigidBody(ground.get());
  }

  // The chassis on the road at (x, y), heading (rad) and speed (m/s).
  void add_chassis(double x, double y, double heading, double speed, const scenarios::RoadSurface* surface) {
    // Chassis: the body box sits above the centre of mass, so the CoG height is cog_height at rest.
    btTransform box_offset = btTransform::getIdentity();
    box_offset.setOrigin(btVector3(btScalar((p.cog_to_front - p.cog_to_rear()) / 2.0), 0, btScalar(0.25)));
    chassis_shape.addChildShape(box_offset, &body_shape);
    const double length = p.body_length, height = 1.0;
    const btVector3 inertia(btScalar(p.mass * (p.body_width * p.body_width + height * height) / 12.0),
                            btScalar(p.mass * (length * length + height * height) / 12.0), btScalar(p.yaw_inertia));
    // On the road at (x, y): the body's up axis along the road's normal, its forward axis the heading's direction in
    // the road plane.
    scenarios::RoadSurface::Contact ground_at;
    if (surface) {
      std::size_t hint = static_cast<std::size_t>(-1);
      ground_at = surface->at(x, y, hint);
    }
    const btVector3 up(btScalar(ground_at.normal.x()), btScalar(ground_at.normal.y()), btScalar(ground_at.normal.z()));
    const btVector3 level(btScalar(std::cos(heading)), btScalar(std::sin(heading)), 0);
    const btVector3 forward = (level - up * level.dot(up)).normalized(), left = up.cross(forward);
    btTransform start = btTransform::getIdentity();
    start.setOrigin(btVector3(btScalar(x), btScalar(y), btScalar(ground_at.z)) + up * btScalar(p.cog_height));
    start.setBasis(
        btMatrix3x3(forward.x(), left.x(), up.x(), forward.y(), left.y(), up.y(), forward.z(), left.z(), up.z()));
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(p.mass), nullptr, &chassis_shape, inertia);
    info.m_startWorldTransform = start;  // no motion state: nothing renders from Bullet's interpolation
    chassis = std::make_unique<btRigidBody>(info);
    chassis->setActivationState(DISABLE_DEACTIVATION);
    chassis->setLinearVelocity(forward *
                               btScalar(speed / std::max(1e-9, double(std::hypot(forward.x(), forward.y())))));
    // The chassis collides with nothing: wheels find the road through the raycaster,
    // and a car rolled far enough for its body to touch the road ends the run anyway.
    world.addRigidBody(chassis.get(), 2, 0);
  }

  // The raycast vehicle of the model on the surface, its four wheels and their contacts at the start.
  void add_car(std::shared_ptr<const scenarios::RoadSurface> surface) {
    btRaycastVehicle::btVehicleTuning tuning;
    raycaster = std::make_unique<RoadRaycaster>(ground.get(), std::move(surface));
    if (model == Model::tire)
      car = std::make_unique<internal::TireVehicle>(tuning, chassis.get(), raycaster.get(), p);
    else
      car = std::make_unique<internal::StockVehicle>(tuning, chassis.get(), raycaster.get(), p);
    car->setCoordinateSystem(1, 2, 0);  // right axis y, up z, forward x
    world.addAction(car.get());
    // Suspension is compressed by the static load at rest; place the wheels so the CoG is at cog_height.
    const double static_length = p.suspension_rest_length - p.mass * kGravity / 4.0 / p.suspension_stiffness;
    const double z = static_length + p.wheel_radius - p.cog_height;
    const btVector3 down(0, 0, -1), axle(0, -1, 0);  // axle -y makes +x forward (forward = up x axle)
    for (int i = 0; i < 4; ++i) {
      const bool front = i < 2;
      const double px = front ? p.cog_to_front : -p.cog_to_rear(), py = (i % 2 == 0 ? 1.0 : -1.0) * p.track_width / 2.0;
      btWheelInfo& w = car->addWheel(btVector3(btScalar(px), btScalar(py), btScalar(z)), down, axle,
                                     btScalar(p.suspension_rest_length), btScalar(p.wheel_radius), tuning, front);
      // Bullet scales stiffness and damping by the chassis mass.
      w.m_suspensionStiffness = btScalar(p.suspension_stiffness / p.mass);
      w.m_wheelsDampingCompression = w.m_wheelsDampingRelaxation = btScalar(p.suspension_damping / p.mass);
      w.m_maxSuspensionTravelCm = btScalar(p.suspension_travel * 100.0);
      w.m_maxSuspensionForce = btScalar(p.max_suspension_force);
      w.m_frictionSlip = btScalar(p.friction);
    }
    for (int i = 0; i < 4; ++i) {           // wheel transforms and contacts at the start (logged before the first step)
      car->rayCast(car->getWheelInfo(i));   // suspension length for the transform
      car->updateWheelTransform(i, false);  // clears the contact flag
      car->rayCast(car->getWheelInfo(i));   // sets it again, leaves the transform
      // Bullet leaves the force unset until the first step: the static load of the wheel's axle.
      const double axle_share = i < 2 ? p.cog_to_rear() / p.wheelbase : p.cog_to_front / p.wheelbase;
      car->getWheelInfo(i).m_wheelsSuspensionForce = btScalar(p.mass * kGravity * axle_share / 2.0);
    }
  }

  // The chassis' forward direction in the road plane, and the speed along it: the
  // body's pitch must not turn vertical velocity (Bullet leaves g dt in it at rest)
  // into forward speed, or rolling resistance drives a creep.
  btVector3 level_forward() const {
    btVector3 f = chassis->getWorldTransform().getBasis().getColumn(0);
    f.setZ(0);
    return f.normalized();
  }
  double level_speed() const {
    btVector3 v = chassis->getLinearVelocity();
    v.setZ(0);
    return v.dot(level_forward());
  }

  void update_state() {
    const btTransform& tr = chassis->getWorldTransform();
    const btMatrix3x3& b = tr.getBasis();
    btScalar yaw, pitch_angle, roll_angle;
    b.getEulerZYX(yaw, pitch_angle, roll_angle);
    const btVector3 v = chassis->getLinearVelocity();
    const btVector3 forward = b.getColumn(0), left = b.getColumn(1);
    const btVector3 accel = (v - last_velocity) / btScalar(dt);
    state.position = {tr.getOrigin().x(), tr.getOrigin().y(), tr.getOrigin().z()};
    state.heading = yaw;
    state.pitch = pitch_angle;
    state.roll = roll_angle;
    state.speed = level_speed();
    state.lateral_speed = v.dot(left);
    state.vertical_speed = v.z();
    state.ax = accel.dot(forward);
    state.ay = accel.dot(left);
    const btVector3 specific = accel + btVector3(0, 0, btScalar(kGravity));  // what an accelerometer on the body reads
    state.specific_force = {specific.dot(forward), specific.dot(left), specific.dot(b.getColumn(2))};
    state.yaw_rate = chassis->getAngularVelocity().dot(b.getColumn(2));
    state.steer = steer.value();
    state.drive_force = delivered_drive;
    state.brake_force = brake.value();
  }

  // A front wheel's angle for the single-track angle delta, on the left (side +1) or
  // right (-1): Ackermann geometry turns both about one point on the rear axle's
  // line, tan delta_i = L tan delta / (L - y_i tan delta), blended by `ackermann`.
  double wheel_steer(double delta, double side) const {
    const double t = std::tan(delta), y = side * p.track_width / 2.0;
    return delta + p.ackermann * (std::atan2(p.wheelbase * t, p.wheelbase - y * t) - delta);
  }

  void step(const Command& c) {
    const double delta =
        std::clamp(steer.update(std::clamp(c.steer, -p.max_steer, p.max_steer)), -p.max_steer, p.max_steer);
    const double v = level_speed();
    // The lag acts on the command; the force and power limits on what the drive delivers.
    delivered_drive =
        std::min(drive.update(std::clamp(c.drive_force, 0.0, p.max_drive_force)), p.drive_force_limit(std::abs(v)));
    const double braking = brake.update(std::clamp(c.brake_force, 0.0, p.max_brake_force));
    for (int i = 0; i < 4; ++i) {
      const bool front = i < 2;
      car->setSteeringValue(btScalar(front ? wheel_steer(delta, i % 2 == 0 ? 1.0 : -1.0) : 0.0), i);
      car->applyEngineForce(btScalar(front ? delivered_drive / 2.0 : 0.0), i);  // front-wheel drive
    }
    car->set_total_brake(braking);  // shared between the wheels in each friction step
    // Rolling resistance and drag, along the chassis' forward direction in the road plane.
    chassis->applyCentralForce(level_forward() * btScalar(-p.resistance(v)));
    chassis->applyCentralForce(
        btVector3(btScalar(external_force.x()), btScalar(external_force.y()), btScalar(external_force.z())));
    last_velocity = chassis->getLinearVelocity();
    world.stepSimulation(btScalar(dt), 0, btScalar(dt));
    state.t += dt;
    update_state();
  }
};

Vehicle::Vehicle(const VehicleParams& params, Model model, double physics_dt, double x, double y, double heading,
                 double speed, std::shared_ptr<const scenarios::RoadSurface> surface)
    : impl_(std::make_unique<Impl>(params, model, physics_dt, x, y, heading, speed, std::move(surface))) {}
void Vehicle::set_road_friction(const std::array<double, 4>& mu) {
  for (int i = 0; i < 4; ++i) impl_->car->getWheelInfo(i).m_frictionSlip = btScalar(mu[static_cast<std::size_t>(i)]);
}
void Vehicle::set_external_force(const Eigen::Vector3d& force) { impl_->external_force = force; }

Vehicle::~Vehicle() {
  impl_->world.removeAction(impl_->car.get());
  impl_->world.removeRigidBody(impl_->chassis.get());
  impl_->world.removeRigidBody(impl_->ground.get());
}
void Vehicle::step(const Command& command) { impl_->step(command); }
double Vehicle::dt() const { return impl_->dt; }
const State& Vehicle::state() const { return impl_->state; }
const VehicleParams& Vehicle::params() const { return impl_->p; }

std::array<WheelState, 4> Vehicle::wheels() const {
  std::array<WheelState, 4> out;
  const internal::RecordingVehicle& car = *impl_->car;
  for (int i = 0; i < 4; ++i) {
    const btWheelInfo& w = car.getWheelInfo(i);
    const btTransform& t = w.m_worldTransform;
    const btQuaternion q = t.getRotation();
    WheelState& ws = out[static_cast<std::size_t>(i)];
    ws.position = {t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z()};
    ws.orientation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    ws.in_contact = w.m_raycastInfo.m_isInContact;
    ws.normal_load = ws.in_contact ? w.m_wheelsSuspensionForce : 0.0;
    ws.friction_use = car.friction_use(i);
    ws.longitudinal_force = car.longitudinal_force(i), ws.lateral_force = car.lateral_force(i);
    ws.locked = car.locked(i);
    ws.suspension_length = car.suspension_length(i);
  }
  return out;
}

}  // namespace calmride::vehicle
