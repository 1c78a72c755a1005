#include "calmride/tracking/closed_loop.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/enum_names.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/tracking/controllers.hpp"
#include "reference.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <type_traits>

namespace calmride::tracking {
void validate(const SimOptions& o, const std::string& source) {
  const std::pair<const char*, double> positive[] = {{"physics_dt", o.physics_dt},
                                                     {"log_dt", o.log_dt},
                                                     {"max_path_error", o.max_path_error},
                                                     {"max_heading_error", o.max_heading_error},
                                                     {"max_roll", o.max_roll},
                                                     {"stall_time", o.stall_time}};
  for (const auto& [name, v] : positive)
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(source, name, number_text(v), "must be a positive number");
  if (o.physics_dt > 0.01) throw InputError(source, "physics_dt", number_text(o.physics_dt), "must be at most 0.01 s");
}

namespace {

Eigen::Vector3d world_velocity(const vehicle::State& s) {
  return {s.speed * std::cos(s.heading) - s.lateral_speed * std::sin(s.heading),
          s.speed * std::sin(s.heading) + s.lateral_speed * std::cos(s.heading), s.vertical_speed};
}

// The stop rules, checked at every log sample.
class StopRules {
 public:
  explicit StopRules(const SimOptions& o) : options_(o) {}
  // The reference followed now; reaching its end completes the run only if it is the last.
  void follow(const internal::Reference& ref, bool last) { ref_ = &ref, last_ = last; }
  // Why to stop now, if at all; `detail` gets the measured value.
  std::optional<StopReason> check(const vehicle::State& s, const scenarios::PathErrors& e, double ref_speed,
                                  std::string& detail) {
    std::optional<StopReason> reason;
    const bool finite = s.position.allFinite() && std::isfinite(s.speed) && std::isfinite(s.lateral_speed) &&
                        std::isfinite(s.heading) && std::isfinite(s.yaw_rate) && std::isfinite(s.roll) &&
                        std::isfinite(s.pitch) && std::isfinite(e.lateral) && std::isfinite(e.heading);
    if (!finite) {
      detail = "non-finite vehicle state at t = " + number_text(s.t) + " s";
      return StopReason::diverged;
    }
    if (last_ && (e.along >= ref_->length() - 0.05 || s.t > ref_->duration() + 10.0))
      reason = StopReason::completed;
    else if (std::abs(e.lateral) > options_.max_path_error)
      reason = StopReason::left_road, detail = number_text(e.lateral) + " m from the path";
    else if (std::abs(e.heading) > options_.max_heading_error)
      reason = StopReason::spun, detail = "heading error " + number_text(e.heading) + " rad";
    else if (std::abs(s.roll) > options_.max_roll)
      reason = StopReason::flipped, detail = "roll " + number_text(s.roll) + " rad";
    if (s.speed < 0.5 && ref_speed > 1.0) {
      if (slow_since_ < 0.0) slow_since_ = s.t;
      if (s.t - slow_since_ > options_.stall_time) reason = StopReason::stalled, detail.clear();
    } else {
      slow_since_ = -1.0;
    }
    return reason;
  }

 private:
  const SimOptions& options_;
  const internal::Reference* ref_ = nullptr;
  bool last_ = true;
  double slow_since_ = -1.0;  // s, when the car fell below 0.5 m/s while the plan moved
};

}  // namespace

std::string SimLog::stop_text() const {
  switch (stop_reason) {
    case StopReason::completed:
      return "completed";
    case StopReason::left_road:
      return "left the road (" + stop_detail + ")";
    case StopReason::spun:
      return "spun (" + stop_detail + ")";
    case StopReason::flipped:
      return "flipped (" + stop_detail + ")";
    case StopReason::diverged:
      return "diverged (" + stop_detail + ")";
    case StopReason::stalled:
      return "stalled";
    case StopReason::read_from_file:
      return "read from " + stop_detail;
  }
  return "?";
}

struct ClosedLoop::Impl {
  SimOptions options;
  vehicle::VehicleParams params;
  std::unique_ptr<internal::Reference> ref;
  vehicle::Vehicle car;
  int control_every, log_every;
  double control_dt;
  std::unique_ptr<LateralController> lateral;
  std::unique_ptr<LongitudinalController> longitudinal;
  StopRules stop;
  SimLog log;
  vehicle::Command command;
  ReferenceSample sample;
  std::size_t hint = 0;
  Eigen::Vector3d log_velocity_start;
  long step = 0;
  bool stopped = false;
  std::chrono::steady_clock::duration wall{};
  std::optional<RoadConditions> conditions;  // this loop's own copy (projection hints)

  Impl(const planner::Plan& plan, const vehicle::VehicleParams& p, vehicle::Model model, Controller controller,
       const Gains& gains, const SimOptions& o)
      : options(o),
        params(p),
        ref(std::make_unique<internal::Reference>(plan)),
        car(p, model, o.physics_dt, plan.rows.front().x - o.initial_offset * std::sin(plan.rows.front().heading),
            plan.rows.front().y + o.initial_offset * std::cos(plan.rows.front().heading), plan.rows.front().heading,
            plan.rows.front().v, o.surface),
        control_every(std::max(1, static_cast<int>(std::lround(gains.control_dt / o.physics_dt)))),
        log_every(std::max(1, static_cast<int>(std::lround(o.log_dt / o.physics_dt)))),
        control_dt(control_every * o.physics_dt),
        lateral(make_lateral_controller(controller, gains, p)),
        longitudinal(make_longitudinal_controller(gains, p)),
        stop(options),
        log_velocity_start(world_velocity(car.state())) {
    if (o.conditions) conditions.emplace(*o.conditions);
    sample.v = plan.rows.front().v;
    log.rows.reserve(static_cast<std::size_t>((ref->duration() + 10.0) / o.log_dt) +
                     2);  // the longest run the stop rules allow
  }

  void follow(const planner::Plan& plan, bool last) {
    ref = std::make_unique<internal::Reference>(plan);
    stop.follow(*ref, last);
    sample.path = &ref->path();
    const vehicle::State& s = car.state();  // a new path: find the car on it
    hint = ref->path().errors(Eigen::Vector2d(s.position.x(), s.position.y()), s.heading).segment;
  }

  bool run_until(double t_end) {
    const auto wall_start = std::chrono::steady_clock::now();
    while (!stopped && car.state().t < t_end - 0.5 * options.physics_dt) advance();
    wall += std::chrono::steady_clock::now() - wall_start;
    return !stopped;
  }

  // One physics step, with the controllers and the log when they are due.
  void advance() {
    const vehicle::State& s = car.state();
    const Eigen::Vector2d cog(s.position.x(), s.position.y());
    if (step % control_every == 0) {
      sample.cog = ref->path().errors_near(cog, s.heading, hint, 5, 40);
      hint = sample.cog.segment;
      const auto schedule = ref->at(s.t);
      sample.s = schedule.s, sample.v = schedule.v, sample.a = schedule.a;
      // Curvature previewed by the steering lag, so the wheels turn when the path does.
      const double preview =
          std::max(s.speed, 0.0) * (params.steer_time_constant + params.steer_dead_time + control_dt);
      sample.curvature = ref->path().curvature_at(sample.cog.along + preview);
      command.steer = lateral->step(sample, s, control_dt);
      const double force = longitudinal->step(sample, s, control_dt);
      command.drive_force = std::max(force, 0.0);
      command.brake_force = std::max(-force, 0.0);
      if (conditions) {  // the road under the axles and the wind, at the control rate
        const Eigen::Vector2d forward(std::cos(s.heading), std::sin(s.heading));
        car.set_road_friction(
            conditions->friction(cog + params.cog_to_front * forward, cog - params.cog_to_rear() * forward));
        car.set_external_force(conditions->wind(s.t, cog, s.heading));
      }
    }
    if (step % log_every == 0 && record(s, cog)) {
      stopped = true;
      return;
    }
    car.step(command);
    ++step;
  }

  // Logs the current state; true when a stop rule fires.
  bool record(const vehicle::State& s, const Eigen::Vector2d& cog) {
    const Eigen::Vector3d vel = world_velocity(s);
    const double window = step == 0 ? 1.0 : log_every * options.physics_dt;
    const Eigen::Vector3d accel =
        step == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d((vel - log_velocity_start) / window);
    log_velocity_start = vel;
    LogRow r;
    r.t = s.t, r.x = s.position.x(), r.y = s.position.y(), r.z = s.position.z();
    r.heading = s.heading, r.roll = s.roll, r.pitch = s.pitch, r.v = s.speed;
    // Mean acceleration over the log interval, in the chassis frame (gravity-free).
    r.ax = accel.x() * std::cos(s.heading) + accel.y() * std::sin(s.heading);
    r.ay = -accel.x() * std::sin(s.heading) + accel.y() * std::cos(s.heading);
    r.az = accel.z();
    // The body's axes from yaw, pitch, roll (Z-Y-X), to express the mean specific force in them.
    const Eigen::Matrix3d body =
        (Eigen::AngleAxisd(s.heading, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(s.pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(s.roll, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    r.specific_force = step == 0 ? s.specific_force
                                 : Eigen::Vector3d(body.transpose() * (accel + Eigen::Vector3d(0, 0, core::kGravity)));
    r.yaw_rate = s.yaw_rate, r.steer = s.steer, r.drive_force = s.drive_force, r.brake_force = s.brake_force;
    const scenarios::PathErrors e = ref->path().errors_near(cog, s.heading, hint, 5, 40);
    r.lat_error = e.lateral, r.heading_error = e.heading, r.speed_error = s.speed - sample.v;
    r.along_error = e.along - ref->at(s.t).s;
    r.wheels = car.wheels();
    for (const auto& w : r.wheels) r.friction_use = std::max(r.friction_use, w.friction_use);
    r.steer_command = command.steer, r.drive_command = command.drive_force, r.brake_command = command.brake_force;
    log.rows.push_back(r);
    if (const std::optional<StopReason> reason = stop.check(s, e, sample.v, log.stop_detail)) {
      if (*reason == StopReason::diverged) log.rows.pop_back();  // no non-finite row in the log
      log.stop_reason = *reason;
      log.stop_time = s.t;
      return true;
    }
    return false;
  }
};

ClosedLoop::ClosedLoop(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model,
                       Controller controller, const Gains& gains, const SimOptions& options) {
  validate(gains, "gains");
  validate(options, "simulation options");
  impl_ = std::make_unique<Impl>(plan, params, model, controller, gains, options);
  impl_->follow(plan, true);
}
ClosedLoop::~ClosedLoop() = default;

void ClosedLoop::follow(const planner::Plan& plan, bool last) { impl_->follow(plan, last); }
bool ClosedLoop::run_until(double t) { return impl_->run_until(t); }
const vehicle::State& ClosedLoop::state() const { return impl_->car.state(); }
bool ClosedLoop::stopped() const { return impl_->stopped; }
const SimLog& ClosedLoop::log() const { return impl_->log; }

SimLog ClosedLoop::finish() {
  SimLog out = std::move(impl_->log);
  out.wall_time_s = std::chrono::duration<double>(impl_->wall).count();
  out.controller = impl_->lateral->statistics();
  return out;
}

SimLog simulate(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model,
                Controller controller, const Gains& gains, const SimOptions& options) {
  ClosedLoop loop(plan, params, model, controller, gains, options);
  // The longest run the stop rules allow: the plan's duration and 10 s.
  loop.run_until(std::numeric_limits<double>::infinity());
  return loop.finish();
}

planner::AccelerationSeries achieved_series(const SimLog& log) {
  planner::AccelerationSeries s;
  for (std::size_t k = 1; k < log.rows.size(); ++k) {
    s.dt.push_back(log.rows[k].t - log.rows[k - 1].t);
    s.ax.push_back(log.rows[k].ax);
    s.ay.push_back(log.rows[k].ay);
  }
  return s;
}

planner::VehicleMotion achieved_motion(const SimLog& log) {
  planner::VehicleMotion m;
  for (const LogRow& r : log.rows) {
    m.t.push_back(r.t), m.roll.push_back(r.roll), m.pitch.push_back(r.pitch);
    m.yaw_rate.push_back(r.yaw_rate);
    m.acceleration.emplace_back(r.ax, r.ay, r.az);
  }
  return m;
}

}  // namespace calmride::tracking
