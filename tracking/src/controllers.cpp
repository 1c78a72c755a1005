#include "calmride/tracking/controllers.hpp"

#include "calmride/core/discretise.hpp"
#include "mpc.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>

namespace calmride::tracking {
namespace {

// The car's understeer gradient for the steady-state steering K v^2 kappa (0 when not fed forward).
double understeer_gradient(const Gains& gains, const vehicle::VehicleParams& params) {
  return gains.understeer_feedforward ? params.understeer_gradient() : 0.0;
}

Eigen::Vector2d forward(const vehicle::State& s) { return {std::cos(s.heading), std::sin(s.heading)}; }
Eigen::Vector2d cog(const vehicle::State& s) { return {s.position.x(), s.position.y()}; }

class PurePursuit final : public LateralController {
 public:
  PurePursuit(const Gains& g, const vehicle::VehicleParams& p)
      : gains_(g.pure_pursuit), wheelbase_(p.wheelbase), rear_(p.cog_to_rear()) {}
  double step(const ReferenceSample& ref, const vehicle::State& s, double) override {
    const double v = std::max(s.speed, 0.0);
    const Eigen::Vector2d rear = cog(s) - rear_ * forward(s);
    const scenarios::PathErrors re = ref.path->errors_near(rear, s.heading, ref.cog.segment, 5, 40);
    const double lookahead = std::max(gains_.min_lookahead, gains_.lookahead_time * v);
    const Eigen::Vector2d target = ref.path->point_at(re.along + lookahead) - rear;
    const double alpha = std::atan2(target.y(), target.x()) - s.heading;
    return std::atan(2.0 * wheelbase_ * std::sin(alpha) / std::max(target.norm(), 1e-3));
  }

 private:
  decltype(Gains::pure_pursuit) gains_;
  double wheelbase_, rear_;
};

class Stanley final : public LateralController {
 public:
  Stanley(const Gains& g, const vehicle::VehicleParams& p)
      : gains_(g.stanley), front_(p.cog_to_front), understeer_(understeer_gradient(g, p)) {}
  double step(const ReferenceSample& ref, const vehicle::State& s, double) override {
    const double v = std::max(s.speed, 0.0);
    const Eigen::Vector2d front = cog(s) + front_ * forward(s);
    const scenarios::PathErrors fe = ref.path->errors_near(front, s.heading, ref.cog.segment, 5, 40);
    // The heading term already supplies the kinematic steady-state steer (the front axle's
    // heading error on a curve is -L kappa), so only the understeer part is fed forward.
    return understeer_ * v * v * ref.curvature - fe.heading -
           std::atan(gains_.gain * fe.lateral / (v + gains_.softening));
  }

 private:
  decltype(Gains::stanley) gains_;
  double front_, understeer_;
};

// Discrete LQR gain for the kinematic path-error model at speed v with the
// steering lag as a state: x = [e_y, e_psi, delta - delta_ff],
// e_y' = v e_psi, e_psi' = v / L (delta - delta_ff), delta' = (u - delta) / tau.
Eigen::RowVector3d lqr_gain(double v, double wheelbase, double tau, double dt, const decltype(Gains::lqr)& g) {
  v = std::max(v, 1.0);
  Eigen::Matrix3d ac;
  ac << 0.0, v, 0.0, 0.0, 0.0, v / wheelbase, 0.0, 0.0, -1.0 / tau;
  const Eigen::Vector3d bc(0.0, 0.0, 1.0 / tau);
  const core::DiscreteSystem d = core::zero_order_hold(ac, bc, dt);
  const Eigen::Matrix3d a = d.phi;
  const Eigen::Vector3d b = d.gamma;
  const Eigen::Matrix3d q = Eigen::Vector3d(g.q_lateral, g.q_heading, 0.0).asDiagonal();
  Eigen::Matrix3d p = q;
  for (int i = 0; i < 5000; ++i) {  // Riccati iteration to the stationary solution
    const double s = g.r_steer + b.dot(p * b);
    const Eigen::Matrix3d next = q + a.transpose() * p * a - (a.transpose() * p * b) * (b.transpose() * p * a) / s;
    const bool done = (next - p).cwiseAbs().maxCoeff() < 1e-10 * p.cwiseAbs().maxCoeff();
    p = next;
    if (done) break;
  }
  return (b.transpose() * p * a) / (g.r_steer + b.dot(p * b));
}

class Lqr final : public LateralController {
 public:
  Lqr(const Gains& g, const vehicle::VehicleParams& p)
      : gains_(g.lqr), params_(p), understeer_(understeer_gradient(g, p)) {}
  double step(const ReferenceSample& ref, const vehicle::State& s, double dt) override {
    const double v = std::max(s.speed, 0.0), kappa = ref.curvature;
    const double a = params_.cog_to_front, b = params_.cog_to_rear(), wheelbase = params_.wheelbase;
    const double feedforward = std::atan(wheelbase * kappa) + understeer_ * v * v * kappa;
    const int bin = static_cast<int>(v / 0.5);  // gains by speed in 0.5 m/s bins
    auto it = cache_.find(bin);
    if (it == cache_.end())
      it = cache_.emplace(bin, lqr_gain(0.5 * bin + 0.25, wheelbase, params_.steer_time_constant, dt, gains_)).first;
    // In steady cornering the body slips by beta = kappa (b - a m v^2 / (2 C_r L)) (kinematic: b kappa),
    // so the heading error the car should hold at its centre of mass is -beta, not 0.
    const double rear_slip = a * params_.mass * v * v / (2.0 * params_.cornering_stiffness_rear * wheelbase);
    const double beta = kappa * (b - rear_slip);
    return feedforward -
           it->second.dot(Eigen::Vector3d(ref.cog.lateral, ref.cog.heading + beta, s.steer - feedforward));
  }

 private:
  decltype(Gains::lqr) gains_;
  vehicle::VehicleParams params_;
  double understeer_;
  std::map<int, Eigen::RowVector3d> cache_;
};

// Feedforward m a + resistances, PI on the speed error, P on the along-track
// (schedule) error.
class FeedforwardPi final : public LongitudinalController {
 public:
  FeedforwardPi(const Gains& g, const vehicle::VehicleParams& p) : gains_(g.longitudinal), params_(p) {}
  double step(const ReferenceSample& ref, const vehicle::State& s, double dt) override {
    const double speed_error = ref.v - s.speed, along_error = ref.s - ref.cog.along;
    speed_integral_ = std::clamp(speed_integral_ + speed_error * dt, -5.0, 5.0);
    return params_.mass * (ref.a + gains_.kp * speed_error + gains_.ki * speed_integral_ + gains_.ks * along_error) +
           params_.resistance(s.speed);
  }

 private:
  decltype(Gains::longitudinal) gains_;
  vehicle::VehicleParams params_;
  double speed_integral_ = 0.0;  // m, clamped to +-5
};

}  // namespace

std::unique_ptr<LateralController> make_lateral_controller(Controller controller, const Gains& gains,
                                                           const vehicle::VehicleParams& params) {
  switch (controller) {
    case Controller::pure_pursuit:
      return std::make_unique<PurePursuit>(gains, params);
    case Controller::stanley:
      return std::make_unique<Stanley>(gains, params);
    case Controller::lqr:
      return std::make_unique<Lqr>(gains, params);
    case Controller::mpc:
      return std::make_unique<internal::Mpc>(gains, params);
  }
  return nullptr;
}

std::unique_ptr<LongitudinalController> make_longitudinal_controller(const Gains& gains,
                                                                     const vehicle::VehicleParams& params) {
  return std::make_unique<FeedforwardPi>(gains, params);
}

}  // namespace calmride::tracking
