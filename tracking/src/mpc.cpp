#include "mpc.hpp"

#include "calmride/core/discretise.hpp"
#include "calmride/core/interpolate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace calmride::tracking::internal {
namespace {

constexpr double kRateMargin = 0.9;  // of the actuator's rate limit the plan may use: |u - delta| <= margin tau rate

// The stationary Riccati cost of x' = a x + b u with stage cost x'Qx + r u^2.
Eigen::MatrixXd riccati(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::MatrixXd& q, double r) {
  Eigen::MatrixXd p = q;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::VectorXd pb = p * b;
    const Eigen::MatrixXd next =
        q + a.transpose() * p * a - (a.transpose() * pb) * (pb.transpose() * a) / (r + b.dot(pb));
    const bool done = (next - p).cwiseAbs().maxCoeff() < 1e-10 * p.cwiseAbs().maxCoeff();
    p = next;
    if (done) break;
  }
  return p;
}

}  // namespace

Mpc::Mpc(const Gains& gains, const vehicle::VehicleParams& params)
    : gains_(gains.mpc),
      params_(params),
      understeer_(gains.understeer_feedforward ? params.understeer_gradient() : 0.0) {}

// Kinematic: e_y' = v (e_psi + beta), e_psi' = v (delta - delta_ss) / (L + K v^2), delta' = (u - delta) / tau,
// with the body slip beta = c delta that the steer sets (c: beta / delta in steady cornering at v).
// Dynamic (linear tires, C per tire; Rajamani 2012, 2.45): the lateral and yaw error rates as states.
MpcModelAt Mpc::build(double v, double control_dt) const {
  const bool kinematic = gains_.model == MpcModel::kinematic;
  const int n = kinematic ? 3 : 5, d = n - 1;  // d: the steering angle's index
  Eigen::MatrixXd ac = Eigen::MatrixXd::Zero(n, n), bc = Eigen::MatrixXd::Zero(n, 1 + n);
  const double tau = params_.steer_time_constant;
  if (kinematic) {
    ac(0, 1) = v, ac(0, 2) = v * slip_per_steer(v), ac(1, 2) = v / effective_wheelbase(v);
  } else {
    const double m = params_.mass, iz = params_.yaw_inertia, a = params_.cog_to_front, b = params_.cog_to_rear();
    const double cf = params_.cornering_stiffness_front, cr = params_.cornering_stiffness_rear;
    const double c1 = 2 * cf + 2 * cr, c2 = 2 * cf * a - 2 * cr * b, c3 = 2 * cf * a * a + 2 * cr * b * b;
    ac(0, 1) = 1.0, ac(2, 3) = 1.0;
    ac(1, 1) = -c1 / (m * v), ac(1, 2) = c1 / m, ac(1, 3) = -c2 / (m * v), ac(1, 4) = 2 * cf / m;
    ac(3, 1) = -c2 / (iz * v), ac(3, 2) = c2 / iz, ac(3, 3) = -c3 / (iz * v), ac(3, 4) = 2 * cf * a / iz;
  }
  ac(d, d) = -1.0 / tau, bc(d, 0) = 1.0 / tau;
  bc.rightCols(n).setIdentity();  // the affine term enters as an input held over the step
  MpcModelAt m;
  m.n = n, m.speed = v;
  const core::DiscreteSystem step = core::zero_order_hold(ac, bc, gains_.dt);
  m.a = step.phi, m.b = step.gamma.col(0), m.f = step.gamma.rightCols(n);
  const core::DiscreteSystem ctrl = core::zero_order_hold(ac, bc, control_dt);
  m.a_ctrl = ctrl.phi, m.b_ctrl = ctrl.gamma.col(0), m.f_ctrl = ctrl.gamma.rightCols(n);
  m.q = Eigen::MatrixXd::Zero(n, n);
  m.q(0, 0) = gains_.q_lateral, m.q(kinematic ? 1 : 2, kinematic ? 1 : 2) = gains_.q_heading;
  m.terminal = gains_.terminal * riccati(m.a, m.b, m.q, gains_.r_steer);
  // x_k+1 = A^(k-j) B u_j summed: column j of the stacked response.
  const int horizon = gains_.horizon;
  m.inputs = Eigen::MatrixXd::Zero(n * horizon, horizon);
  for (int j = 0; j < horizon; ++j) {
    Eigen::VectorXd x = m.b;
    for (int k = j; k < horizon; ++k, x = m.a * x) m.inputs.block(k * n, j, n, 1) = x;
  }
  Eigen::MatrixXd weights = Eigen::MatrixXd::Zero(n * horizon, n * horizon);
  for (int k = 0; k < horizon; ++k) weights.block(k * n, k * n, n, n) = k + 1 < horizon ? m.q : m.terminal;
  m.qp.resize(horizon);
  m.qp.hessian = m.inputs.transpose() * weights * m.inputs;
  m.qp.hessian.diagonal().array() += gains_.r_steer;
  const double rho = gains_.r_steer_rate / (gains_.dt * gains_.dt);  // (u_k - u_k-1)^2, u_-1 the last command
  for (int k = 0; k < horizon; ++k) {
    m.qp.hessian(k, k) += rho * (k + 1 < horizon ? 2.0 : 1.0);
    if (k > 0) m.qp.hessian(k, k - 1) -= rho, m.qp.hessian(k - 1, k) -= rho;
  }
  add_constraint_rows(m);
  return m;
}

// Rows 0..N-1: u_k; N..2N-1: u_k - delta_k (the actuator's rate); 2N..3N-1 (with a limit): delta_k+1.
void Mpc::add_constraint_rows(MpcModelAt& m) const {
  const int horizon = gains_.horizon, d = m.n - 1;
  for (int k = 0; k < horizon; ++k) {
    m.qp.add_row(k, k, -params_.max_steer, params_.max_steer);
    m.qp.rows(k, k) = 1.0;
  }
  for (int k = 0; k < horizon; ++k) {
    m.qp.add_row(0, k, 0.0, 0.0);  // bounds per solve
    const int row = horizon + k;
    m.qp.rows(row, k) = 1.0;
    if (k > 0) m.qp.rows.row(row).head(k) -= m.inputs.row((k - 1) * m.n + d).head(k);
  }
  if (gains_.max_lateral_accel <= 0.0) return;
  for (int k = 0; k < horizon; ++k) {
    m.qp.add_row(0, k, 0.0, 0.0);
    m.qp.rows.row(2 * horizon + k).head(k + 1) = m.inputs.row(k * m.n + d).head(k + 1);
  }
}

MpcModelAt& Mpc::model_at(double speed, double control_dt) {
  const int bin = static_cast<int>(std::max(speed, 1.0) / 0.5);  // 0.5 m/s bins, as the LQR's gains
  auto it = cache_.find(bin);
  if (it == cache_.end()) it = cache_.emplace(bin, build(0.5 * bin + 0.25, control_dt)).first;
  return it->second;
}

double Mpc::effective_wheelbase(double v) const { return params_.wheelbase + understeer_ * v * v; }

// Steady cornering slips the body by beta = kappa (b - a m v^2 / (2 C_r L)) at delta = L_eff kappa.
double Mpc::slip_per_steer(double v) const {
  const double a = params_.cog_to_front, b = params_.cog_to_rear(), l = params_.wheelbase;
  return (b - a * params_.mass * v * v / (2.0 * params_.cornering_stiffness_rear * l)) / effective_wheelbase(v);
}

// The kinematic steer with the understeer fed forward, as the LQR's feedforward.
double Mpc::steady_steer(double v, double kappa) const {
  return std::atan(params_.wheelbase * kappa) + understeer_ * v * v * kappa;
}

Eigen::VectorXd Mpc::affine(double v, double kappa) const {
  if (gains_.model == MpcModel::kinematic)  // linear about the steady-state steer (the LQR's feedforward)
    return Eigen::Vector3d(0.0, -v / effective_wheelbase(v) * steady_steer(v, kappa), 0.0);
  const double m = params_.mass, iz = params_.yaw_inertia, a = params_.cog_to_front, b = params_.cog_to_rear();
  const double cf = params_.cornering_stiffness_front, cr = params_.cornering_stiffness_rear;
  const double c2 = 2 * cf * a - 2 * cr * b, c3 = 2 * cf * a * a + 2 * cr * b * b, yaw = v * kappa;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(5);
  f(1) = (-c2 / (m * v) - v) * yaw, f(3) = -c3 / (iz * v) * yaw;
  return f;
}

// The steady state on a curve: no lateral error and no error rates.
Eigen::VectorXd Mpc::reference(double v, double kappa) const {
  if (gains_.model == MpcModel::kinematic) {
    const double steer = steady_steer(v, kappa);
    return Eigen::Vector3d(0.0, -slip_per_steer(v) * steer, steer);
  }
  const Eigen::VectorXd f = affine(v, kappa);
  const double m = params_.mass, iz = params_.yaw_inertia, a = params_.cog_to_front, b = params_.cog_to_rear();
  const double cf = params_.cornering_stiffness_front, cr = params_.cornering_stiffness_rear;
  Eigen::Matrix2d k;  // rows: e_y'' = 0 and e_psi'' = 0 in (e_psi, delta)
  k << (2 * cf + 2 * cr) / m, 2 * cf / m, (2 * cf * a - 2 * cr * b) / iz, 2 * cf * a / iz;
  const Eigen::Vector2d e = k.lu().solve(-Eigen::Vector2d(f(1), f(3)));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(5);
  x(2) = e(0), x(4) = e(1);
  return x;
}

Eigen::VectorXd Mpc::measured_state(const ReferenceSample& ref, const vehicle::State& s, double kappa) const {
  if (gains_.model == MpcModel::kinematic) return Eigen::Vector3d(ref.cog.lateral, ref.cog.heading, s.steer);
  Eigen::VectorXd x(5);
  const double v = std::max(s.speed, 1.0);
  x << ref.cog.lateral, s.lateral_speed * std::cos(ref.cog.heading) + v * std::sin(ref.cog.heading), ref.cog.heading,
      s.yaw_rate - v * kappa, s.steer;
  return x;
}

// The state when the next command starts to act: after the commands inside the dead time.
Eigen::VectorXd Mpc::predicted_start(const MpcModelAt& m, Eigen::VectorXd x, double kappa) const {
  const Eigen::VectorXd f = m.f_ctrl * affine(m.speed, kappa);
  for (double u : pending_) x = m.a_ctrl * x + m.b_ctrl * u + f;
  return x;
}

// g = Su' Q (free - reference) - r u_ff - rho u_-1 e_0, and the rows' bounds about the free response.
void Mpc::set_gradient_and_bounds(MpcModelAt& m, const Eigen::VectorXd& x0, const Preview& preview) {
  const std::vector<double>& kappa = preview.kappa;
  const int horizon = gains_.horizon, n = m.n, d = n - 1;
  Eigen::VectorXd offset(n * horizon);  // Q (free - reference) stage by stage
  Eigen::VectorXd x = x0, delta_free(horizon + 1);
  delta_free(0) = x0(d);
  for (int k = 0; k < horizon; ++k) {
    x = m.a * x + m.f * affine(m.speed, kappa[static_cast<std::size_t>(k)]);
    delta_free(k + 1) = x(d);
    const Eigen::VectorXd error = x - reference(m.speed, kappa[static_cast<std::size_t>(k) + 1]);
    offset.segment(k * n, n) = (k + 1 < horizon ? m.q : m.terminal) * error;
  }
  m.qp.gradient = m.inputs.transpose() * offset;
  const double rho = gains_.r_steer_rate / (gains_.dt * gains_.dt);
  for (int k = 0; k < horizon; ++k)
    m.qp.gradient(k) -= gains_.r_steer * reference(m.speed, preview.kappa_lead[static_cast<std::size_t>(k)])(d);
  m.qp.gradient(0) -= rho * last_command_;
  const double rate = kRateMargin * params_.steer_time_constant * params_.max_steer_rate;
  for (int k = 0; k < horizon; ++k)
    m.qp.lower(horizon + k) = delta_free(k) - rate, m.qp.upper(horizon + k) = delta_free(k) + rate;
  if (gains_.max_lateral_accel <= 0.0) return;
  const double limit =
      gains_.max_lateral_accel * effective_wheelbase(m.speed) / (m.speed * m.speed);  // |delta| turning at the limit
  for (int k = 0; k < horizon; ++k)
    m.qp.lower(2 * horizon + k) = -limit - delta_free(k + 1), m.qp.upper(2 * horizon + k) = limit - delta_free(k + 1);
}

double Mpc::fallback_command(double dt) {
  ++fallbacks_;
  ++failures_[static_cast<std::size_t>(last_.status)];
  if (previous_.size() == 0) return last_command_;
  since_solution_ += dt;
  const int k = std::min(static_cast<int>(since_solution_ / gains_.dt), static_cast<int>(previous_.size()) - 1);
  return previous_(k);
}

double Mpc::step(const ReferenceSample& ref, const vehicle::State& s, double dt) {
  MpcModelAt& m = model_at(s.speed, dt);
  const double v = m.speed, dead = params_.steer_dead_time;
  Preview preview;  // the lag delays the steer by tau: the command's reference leads by it (as the LQR's feedforward)
  for (int k = 0; k <= gains_.horizon; ++k) {
    const double ahead = ref.cog.along + v * (dead + gains_.preview_delay + k * gains_.dt);
    preview.kappa.push_back(ref.path->curvature_at(ahead));
    preview.kappa_lead.push_back(ref.path->curvature_at(ahead + v * params_.steer_time_constant));
  }
  const double kappa_now = ref.path->curvature_at(ref.cog.along + 0.5 * v * dead);
  const Eigen::VectorXd x0 = predicted_start(m, measured_state(ref, s, kappa_now), kappa_now);
  set_gradient_and_bounds(m, x0, preview);
  const auto start = std::chrono::steady_clock::now();
  last_ = solve_qp(m.qp, previous_.size() == gains_.horizon ? previous_ : Eigen::VectorXd());
  solve_ms_.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  iterations_.push_back(last_.iterations);
  last_problem_ = &m.qp;
  double command = 0.0;
  if (last_.converged()) {
    previous_ = last_.x, since_solution_ = 0.0, command = last_.x(0);
  } else {
    command = fallback_command(dt);
  }
  command = std::clamp(command, -params_.max_steer, params_.max_steer);
  last_command_ = command;
  pending_.push_back(command);
  while (static_cast<double>(pending_.size()) > std::round(dead / dt)) pending_.pop_front();
  return command;
}

std::optional<ControllerStatistics> Mpc::statistics() const {
  ControllerStatistics st;
  st.solves = static_cast<int>(solve_ms_.size());
  st.fallbacks = fallbacks_;
  st.fallbacks_by_status = failures_;
  if (solve_ms_.empty()) return st;
  std::vector<double> sorted = solve_ms_;
  std::sort(sorted.begin(), sorted.end());
  st.solve_ms_median = core::nearest_rank(sorted, 0.5), st.solve_ms_p99 = core::nearest_rank(sorted, 0.99);
  st.solve_ms_max = sorted.back();
  double sum = 0.0;
  for (int i : iterations_) sum += i, st.iterations_max = std::max(st.iterations_max, i);
  st.iterations_mean = sum / static_cast<double>(iterations_.size());
  return st;
}

}  // namespace calmride::tracking::internal
