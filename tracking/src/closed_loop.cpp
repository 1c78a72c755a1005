#include "calmride/tracking/closed_loop.hpp"

#include "calmride/core/enum_names.hpp"

#include "calmride/core/discretise.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

namespace calmride::tracking {
namespace {

// The plan as a reference: the waypoint polyline for geometry, and per segment
// constant longitudinal acceleration for the schedule s(t), v(t).
class Reference {
 public:
  explicit Reference(const planner::Plan& plan) : rows_(plan.rows), path_(points(plan)) {
    along_.push_back(0.0);
    for (std::size_t k = 1; k < rows_.size(); ++k) along_.push_back(along_.back() + std::hypot(rows_[k].x - rows_[k - 1].x, rows_[k].y - rows_[k - 1].y));
  }
  const scenarios::Polyline& path() const { return path_; }
  double duration() const { return rows_.back().t; }
  double length() const { return along_.back(); }
  double initial_speed() const { return rows_.front().v; }
  // Schedule at time t: arc length, speed, acceleration (constant per segment).
  struct Sample {
    double s, v, a;
  };
  Sample at(double t) const {
    if (t >= duration()) return {length(), rows_.back().v, 0.0};
    const auto it = std::upper_bound(rows_.begin(), rows_.end(), t, [](double v, const planner::PlanRow& r) { return v < r.t; });
    const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - rows_.begin() - 1, 0));
    const double tau = t - rows_[k].t;
    const double seg = along_[k + 1] - along_[k];
    const double a = (rows_[k + 1].v * rows_[k + 1].v - rows_[k].v * rows_[k].v) / (2.0 * seg);
    return {along_[k] + rows_[k].v * tau + 0.5 * a * tau * tau, rows_[k].v + a * tau, a};
  }
  double curvature(std::size_t segment) const { return rows_[std::min(segment, rows_.size() - 2)].curvature; }

 private:
  static std::vector<Eigen::Vector2d> points(const planner::Plan& plan) {
    std::vector<Eigen::Vector2d> p;
    for (const planner::PlanRow& r : plan.rows) p.emplace_back(r.x, r.y);
    return p;
  }
  std::vector<planner::PlanRow> rows_;
  scenarios::Polyline path_;
  std::vector<double> along_;
};

// Discrete LQR gain for the kinematic path-error model at speed v with the
// steering lag as a state: x = [e_y, e_psi, delta - delta_ff],
// e_y' = v e_psi, e_psi' = v / L (delta - delta_ff), delta' = (u - delta) / tau.
Eigen::RowVector3d lqr_gain(double v, double wheelbase, double tau, double dt, const Gains& g) {
  v = std::max(v, 1.0);
  Eigen::Matrix3d ac;
  ac << 0.0, v, 0.0, 0.0, 0.0, v / wheelbase, 0.0, 0.0, -1.0 / tau;
  const Eigen::Vector3d bc(0.0, 0.0, 1.0 / tau);
  const core::DiscreteSystem d = core::zero_order_hold(ac, bc, dt);
  const Eigen::Matrix3d a = d.phi;
  const Eigen::Vector3d b = d.gamma;
  const Eigen::Matrix3d q = Eigen::Vector3d(g.lqr.q_lateral, g.lqr.q_heading, 0.0).asDiagonal();
  Eigen::Matrix3d p = q;
  for (int i = 0; i < 5000; ++i) {  // Riccati iteration to the stationary solution
    const double s = g.lqr.r_steer + b.dot(p * b);
    const Eigen::Matrix3d next = q + a.transpose() * p * a - (a.transpose() * p * b) * (b.transpose() * p * a) / s;
    const bool done = (next - p).cwiseAbs().maxCoeff() < 1e-10 * p.cwiseAbs().maxCoeff();
    p = next;
    if (done) break;
  }
  return (b.transpose() * p * a) / (g.lqr.r_steer + b.dot(p * b));
}

}  // namespace

constexpr std::array<core::EnumName<Controller>, 3> controller_names{
    {{"stanley", Controller::stanley}, {"pure-pursuit", Controller::pure_pursuit}, {"lqr", Controller::lqr}}};

Controller parse_controller(const std::string& text, const std::string& source) {
  return core::parse_enum(controller_names, text, source, "controller");
}

const char* to_string(Controller c) { return core::enum_name(controller_names, c); }

void validate(const Gains& g, const std::string& source) {
  const std::pair<const char*, double> positive[] = {
      {"pure_pursuit.lookahead_time", g.pure_pursuit.lookahead_time}, {"pure_pursuit.min_lookahead", g.pure_pursuit.min_lookahead},
      {"stanley.gain", g.stanley.gain}, {"stanley.softening", g.stanley.softening},
      {"lqr.q_lateral", g.lqr.q_lateral}, {"lqr.r_steer", g.lqr.r_steer}, {"control_dt", g.control_dt}};
  for (const auto& [name, v] : positive)
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(source, name, number_text(v), "must be a positive number");
  const std::pair<const char*, double> non_negative[] = {{"lqr.q_heading", g.lqr.q_heading}, {"longitudinal.kp", g.longitudinal.kp},
                                                         {"longitudinal.ki", g.longitudinal.ki}, {"longitudinal.ks", g.longitudinal.ks}};
  for (const auto& [name, v] : non_negative)
    if (!(v >= 0.0) || !std::isfinite(v)) throw InputError(source, name, number_text(v), "must be a non-negative number");
}

Gains read_gains(const std::string& path) {
  const nlohmann::json document = read_json_file(path);
  const JsonFields f(document, path, "");
  Gains g;
  auto section = [&](const char* name, std::initializer_list<std::pair<const char*, double*>> keys) {
    if (!f.has(name)) return;
    const JsonFields s = f.object(name);
    for (const auto& [key, target] : keys) *target = s.number(key, *target);
    s.reject_unknown_keys();
  };
  section("pure_pursuit", {{"lookahead_time", &g.pure_pursuit.lookahead_time}, {"min_lookahead", &g.pure_pursuit.min_lookahead}});
  section("stanley", {{"gain", &g.stanley.gain}, {"softening", &g.stanley.softening}});
  section("lqr", {{"q_lateral", &g.lqr.q_lateral}, {"q_heading", &g.lqr.q_heading}, {"r_steer", &g.lqr.r_steer}});
  section("longitudinal", {{"kp", &g.longitudinal.kp}, {"ki", &g.longitudinal.ki}, {"ks", &g.longitudinal.ks}});
  g.understeer_feedforward = f.boolean("understeer_feedforward", g.understeer_feedforward);
  g.control_dt = f.number("control_dt", g.control_dt);
  f.reject_unknown_keys();
  validate(g, path);
  return g;
}

void validate(const SimOptions& o, const std::string& source) {
  const std::pair<const char*, double> positive[] = {{"physics_dt", o.physics_dt}, {"log_dt", o.log_dt},
                                                     {"max_path_error", o.max_path_error}, {"max_heading_error", o.max_heading_error},
                                                     {"max_roll", o.max_roll}, {"stall_time", o.stall_time}};
  for (const auto& [name, v] : positive)
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(source, name, number_text(v), "must be a positive number");
  if (o.physics_dt > 0.01) throw InputError(source, "physics_dt", number_text(o.physics_dt), "must be at most 0.01 s");
}

SimLog simulate(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model, Controller controller,
                const Gains& gains, const SimOptions& options) {
  validate(gains, "gains");
  validate(options, "simulation options");
  const auto wall_start = std::chrono::steady_clock::now();
  const Reference ref(plan);
  const planner::PlanRow& first = plan.rows.front();
  vehicle::Vehicle car(params, model, options.physics_dt, first.x - options.initial_offset * std::sin(first.heading),
                       first.y + options.initial_offset * std::cos(first.heading), first.heading, first.v);
  const int control_every = std::max(1, static_cast<int>(std::lround(gains.control_dt / options.physics_dt)));
  const int log_every = std::max(1, static_cast<int>(std::lround(options.log_dt / options.physics_dt)));
  const double control_dt = control_every * options.physics_dt;
  const double a = params.cog_to_front, b = params.cog_to_rear(), wheelbase = params.wheelbase;
  const double understeer = gains.understeer_feedforward && model == vehicle::Model::tire ? params.understeer_gradient() : 0.0;
  std::map<int, Eigen::RowVector3d> lqr_cache;  // by speed in 0.5 m/s bins

  SimLog log;
  vehicle::Command command;
  double speed_integral = 0.0, slow_since = -1.0;
  std::size_t hint = 0;
  scenarios::PathErrors cog_errors;
  Eigen::Vector3d log_velocity_start;
  auto world_velocity = [](const vehicle::State& s) {
    return Eigen::Vector3d(s.speed * std::cos(s.heading) - s.lateral_speed * std::sin(s.heading),
                           s.speed * std::sin(s.heading) + s.lateral_speed * std::cos(s.heading), 0.0);
  };
  log_velocity_start = world_velocity(car.state());
  double ref_speed = first.v;

  for (long step = 0;; ++step) {
    const vehicle::State& s = car.state();
    const Eigen::Vector2d cog(s.position.x(), s.position.y()), forward(std::cos(s.heading), std::sin(s.heading));
    if (step % control_every == 0) {
      cog_errors = ref.path().errors_near(cog, s.heading, hint, 5, 40);
      hint = cog_errors.segment;
      const auto sched = ref.at(s.t);
      ref_speed = sched.v;
      const double v = std::max(s.speed, 0.0);
      // Curvature feedforward previewed by the steering lag, so the wheels turn when the path does.
      const double preview = v * (params.steer_time_constant + params.steer_dead_time + control_dt);
      const double kappa = ref.curvature(ref.path().errors_near(ref.path().point_at(cog_errors.along + preview), s.heading,
                                                                cog_errors.segment, 0, 40).segment);
      const double feedforward = std::atan(wheelbase * kappa) + understeer * v * v * kappa;
      double steer = 0.0;
      if (controller == Controller::pure_pursuit) {
        const Eigen::Vector2d rear = cog - b * forward;
        const scenarios::PathErrors re = ref.path().errors_near(rear, s.heading, hint, 5, 40);
        const double lookahead = std::max(gains.pure_pursuit.min_lookahead, gains.pure_pursuit.lookahead_time * v);
        const Eigen::Vector2d target = ref.path().point_at(re.along + lookahead) - rear;
        const double alpha = std::atan2(target.y(), target.x()) - s.heading;
        steer = std::atan(2.0 * wheelbase * std::sin(alpha) / std::max(target.norm(), 1e-3));
      } else if (controller == Controller::stanley) {
        const Eigen::Vector2d front = cog + a * forward;
        const scenarios::PathErrors fe = ref.path().errors_near(front, s.heading, hint, 5, 40);
        // The heading term already supplies the kinematic steady-state steer (the front axle's
        // heading error on a curve is -L kappa), so only the understeer part is fed forward.
        steer = understeer * v * v * kappa - fe.heading - std::atan(gains.stanley.gain * fe.lateral / (v + gains.stanley.softening));
      } else {
        const int bin = static_cast<int>(v / 0.5);
        auto it = lqr_cache.find(bin);
        if (it == lqr_cache.end())
          it = lqr_cache.emplace(bin, lqr_gain(0.5 * bin + 0.25, wheelbase, params.steer_time_constant, control_dt, gains)).first;
        // In steady cornering the body slips by beta = kappa (b - a m v^2 / (2 C_r L)) (kinematic: b kappa),
        // so the heading error the car should hold at its centre of mass is -beta, not 0.
        const double rear_slip = model == vehicle::Model::tire
                                     ? a * params.mass * v * v / (2.0 * params.cornering_stiffness_rear * wheelbase)
                                     : 0.0;
        const double beta = kappa * (b - rear_slip);
        steer = feedforward - it->second.dot(Eigen::Vector3d(cog_errors.lateral, cog_errors.heading + beta, s.steer - feedforward));
      }
      // Longitudinal: feedforward m a + resistances, PI on speed, P on the schedule.
      const double speed_error = sched.v - s.speed, along_error = sched.s - cog_errors.along;
      speed_integral = std::clamp(speed_integral + speed_error * control_dt, -5.0, 5.0);
      const double force = params.mass * (sched.a + gains.longitudinal.kp * speed_error + gains.longitudinal.ki * speed_integral +
                                          gains.longitudinal.ks * along_error) +
                           params.resistance(s.speed);
      command.steer = steer;
      command.drive_force = std::max(force, 0.0);
      command.brake_force = std::max(-force, 0.0);
    }

    if (step % log_every == 0) {
      const Eigen::Vector3d vel = world_velocity(s);
      const double window = step == 0 ? 1.0 : log_every * options.physics_dt;
      const Eigen::Vector3d accel = step == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d((vel - log_velocity_start) / window);
      log_velocity_start = vel;
      LogRow r;
      r.t = s.t, r.x = s.position.x(), r.y = s.position.y(), r.z = s.position.z();
      r.heading = s.heading, r.roll = s.roll, r.pitch = s.pitch, r.v = s.speed;
      // Mean acceleration over the log interval, in the chassis frame (gravity-free).
      r.ax = accel.x() * std::cos(s.heading) + accel.y() * std::sin(s.heading);
      r.ay = -accel.x() * std::sin(s.heading) + accel.y() * std::cos(s.heading);
      r.yaw_rate = s.yaw_rate, r.steer = s.steer, r.drive_force = s.drive_force, r.brake_force = s.brake_force;
      const scenarios::PathErrors e = ref.path().errors_near(cog, s.heading, hint, 5, 40);
      r.lat_error = e.lateral, r.heading_error = e.heading, r.speed_error = s.speed - ref_speed;
      r.along_error = e.along - ref.at(s.t).s;
      r.wheels = car.wheels();
      for (const auto& w : r.wheels) r.friction_use = std::max(r.friction_use, w.friction_use);
      r.steer_command = command.steer, r.drive_command = command.drive_force, r.brake_command = command.brake_force;
      log.rows.push_back(r);

      // Stop conditions.
      std::string reason;
      if (e.along >= ref.length() - 0.05 || s.t > ref.duration() + 10.0) reason = "completed";
      else if (std::abs(e.lateral) > options.max_path_error) reason = "left the road (" + number_text(e.lateral) + " m from the path)";
      else if (std::abs(e.heading) > options.max_heading_error) reason = "spun (heading error " + number_text(e.heading) + " rad)";
      else if (std::abs(s.roll) > options.max_roll) reason = "flipped (roll " + number_text(s.roll) + " rad)";
      if (s.speed < 0.5 && ref_speed > 1.0) {
        if (slow_since < 0.0) slow_since = s.t;
        if (s.t - slow_since > options.stall_time) reason = "stalled";
      } else {
        slow_since = -1.0;
      }
      if (!reason.empty()) {
        log.completed = reason == "completed";
        log.stop_reason = reason;
        log.stop_time = s.t;
        break;
      }
    }
    car.step(command);
  }
  log.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return log;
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

}  // namespace calmride::tracking
