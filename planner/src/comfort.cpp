#include "calmride/planner/comfort.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/discretise.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <stdexcept>

namespace calmride::planner {
namespace {
using core::kTwoPi;
}

BandPassFilter::BandPassFilter(double tau1, double tau2, bool normalise)
    : tau1_(tau1), tau2_(tau2), gain_(normalise ? tau1 + tau2 : 1.0) {
  if (!(tau1 > 0.0) || !(tau2 > 0.0)) throw std::invalid_argument("band-pass time constants must be positive");
  if (std::abs(tau1 - tau2) <= 1e-6 * std::max(tau1, tau2))
    throw std::invalid_argument("band-pass time constants must differ (tau1 == tau2 gives a repeated eigenvalue)");
  lambda_[0] = -1.0 / tau1;
  lambda_[1] = -1.0 / tau2;
  // Eigenvectors of A: v_m = [1, a1 + l_m] with a1 = 1/tau1 + 1/tau2.
  Eigen::Matrix2d p;
  p << 1.0, 1.0, 1.0 / tau2, 1.0 / tau1;
  const Eigen::Matrix2d p_inv = p.inverse();
  const Eigen::Vector2d b = b_vector();
  for (int m = 0; m < 2; ++m) {
    modes_[m] = p.col(m) * p_inv.row(m);
    input_[m] = modes_[m] * b / lambda_[m];
  }
}

BandPassFilter BandPassFilter::from_band(double f_low_hz, double f_high_hz, bool normalise) {
  return BandPassFilter(1.0 / (kTwoPi * f_low_hz), 1.0 / (kTwoPi * f_high_hz), normalise);
}

Eigen::Matrix2d BandPassFilter::a_matrix() const {
  Eigen::Matrix2d a;
  a << -1.0 / tau1_ - 1.0 / tau2_, 1.0, -1.0 / (tau1_ * tau2_), 0.0;
  return a;
}

Eigen::Vector2d BandPassFilter::b_vector() const { return {gain_ / (tau1_ * tau2_), 0.0}; }

double BandPassFilter::magnitude(double omega) const {
  return gain_ * omega / std::sqrt((1.0 + tau1_ * tau1_ * omega * omega) * (1.0 + tau2_ * tau2_ * omega * omega));
}

Eigen::Matrix2d BandPassFilter::transition(double dt) const {
  return std::exp(lambda_[0] * dt) * modes_[0] + std::exp(lambda_[1] * dt) * modes_[1];
}

Eigen::Vector2d BandPassFilter::input_gain(double dt) const {
  return (std::exp(lambda_[0] * dt) - 1.0) * input_[0] + (std::exp(lambda_[1] * dt) - 1.0) * input_[1];
}

BandPassFilter ComfortSettings::longitudinal_filter() const {
  return BandPassFilter::from_band(longitudinal_band_hz.low, longitudinal_band_hz.high, normalise_gain);
}
BandPassFilter ComfortSettings::lateral_filter() const {
  return BandPassFilter::from_band(lateral_band_hz.low, lateral_band_hz.high, normalise_gain);
}
int ComfortSettings::tail_steps() const { return static_cast<int>(std::lround(tail_duration / tail_step)); }

void validate(const ComfortSettings& s, const std::string& source) {
  core::validate_fields(s, source);
  if (s.tail_duration / s.tail_step > 100000.0)  // before the conversion to a step count can overflow
    throw InputError(source, "comfort.tail_step", number_text(s.tail_step), "gives more than 100000 tail steps");
}

Eigen::Matrix2d tail_quadratic_form(const BandPassFilter& filter, double tail_step, int tail_steps) {
  const Eigen::Matrix2d phi = filter.transition(tail_step);
  Eigen::RowVector2d row(1.0, 0.0);  // C Phi^j
  Eigen::Matrix2d q = Eigen::Matrix2d::Zero();
  for (int j = 0; j < tail_steps; ++j) {
    row = row * phi;
    q += tail_step * row.transpose() * row;
  }
  return q;
}

ComfortMetrics evaluate_comfort(const AccelerationSeries& series, const ComfortSettings& settings,
                                const FilterStates& initial) {
  const std::size_t n = series.dt.size();
  if (series.ax.size() != n || series.ay.size() != n)
    throw std::invalid_argument("AccelerationSeries: dt, ax and ay differ in length");
  const BandPassFilter lon = settings.longitudinal_filter(), lat = settings.lateral_filter();
  ComfortMetrics m;
  m.ax_w.resize(n);
  m.ay_w.resize(n);
  double x_lon[2] = {initial.longitudinal(0), initial.longitudinal(1)};
  double x_lat[2] = {initial.lateral(0), initial.lateral(1)};
  for (std::size_t k = 0; k < n; ++k) {
    const double dt = series.dt[k], ax = series.ax[k], ay = series.ay[k];
    double next[2];
    lon.step(x_lon, ax, dt, next);
    x_lon[0] = next[0], x_lon[1] = next[1];
    lat.step(x_lat, ay, dt, next);
    x_lat[0] = next[0], x_lat[1] = next[1];
    m.ax_w[k] = x_lon[0];
    m.ay_w[k] = x_lat[0];
    m.d_ms_motion += (x_lon[0] * x_lon[0] + x_lat[0] * x_lat[0]) * dt;
    m.d_ma += (ax * ax + ay * ay) * dt;
    m.travel_time += dt;
    m.peak_ax = std::max(m.peak_ax, std::abs(ax));
    m.peak_ay = std::max(m.peak_ay, std::abs(ay));
    m.peak_a = std::max(m.peak_a, std::hypot(ax, ay));
  }
  m.final_states.longitudinal = {x_lon[0], x_lon[1]};
  m.final_states.lateral = {x_lat[0], x_lat[1]};
  const int tail_steps = settings.tail_steps();
  const Eigen::Matrix2d q_lon = tail_quadratic_form(lon, settings.tail_step, tail_steps);
  const Eigen::Matrix2d q_lat = tail_quadratic_form(lat, settings.tail_step, tail_steps);
  m.d_ms_tail = m.final_states.longitudinal.dot(q_lon * m.final_states.longitudinal) +
                m.final_states.lateral.dot(q_lat * m.final_states.lateral);
  m.d_ms = m.d_ms_motion + m.d_ms_tail;
  m.msdv = std::sqrt(m.d_ms);

  // ISO 2631-1 Wf on the same steps, then its own zero-input tail.
  const StateSpace wf = iso2631_wf();
  std::vector<double> dt_all = series.dt, ax_all = series.ax, ay_all = series.ay;
  dt_all.insert(dt_all.end(), tail_steps, settings.tail_step);
  ax_all.insert(ax_all.end(), tail_steps, 0.0);
  ay_all.insert(ay_all.end(), tail_steps, 0.0);
  const std::vector<double> wx = simulate_zoh(wf, dt_all, ax_all), wy = simulate_zoh(wf, dt_all, ay_all);
  double iso = 0.0;
  for (std::size_t k = 0; k < dt_all.size(); ++k) iso += (wx[k] * wx[k] + wy[k] * wy[k]) * dt_all[k];
  m.msdv_iso_wf = std::sqrt(iso);
  return m;
}

StateSpace StateSpace::then(const StateSpace& next) const {
  const Eigen::Index n1 = a.rows(), n2 = next.a.rows();
  StateSpace r;
  r.a = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  r.a.topLeftCorner(n1, n1) = a;
  r.a.bottomLeftCorner(n2, n1) = next.b * c;
  r.a.bottomRightCorner(n2, n2) = next.a;
  r.b.resize(n1 + n2, 1);
  r.b << b, next.b * d;
  r.c.resize(1, n1 + n2);
  r.c << next.d * c, next.c;
  r.d = next.d * d;
  return r;
}

StateSpace StateSpace::biquad(double b2, double b1, double b0, double a1, double a0) {
  StateSpace s;
  s.a.resize(2, 2);
  s.a << 0.0, 1.0, -a0, -a1;
  s.b.resize(2, 1);
  s.b << 0.0, 1.0;
  s.c.resize(1, 2);
  s.c << b0 - b2 * a0, b1 - b2 * a1;
  s.d.resize(1, 1);
  s.d << b2;
  return s;
}

double StateSpace::magnitude(double omega) const {
  using C = std::complex<double>;
  const Eigen::Index n = a.rows();
  const Eigen::MatrixXcd m = C(0.0, omega) * Eigen::MatrixXcd::Identity(n, n) - a.cast<C>();
  const Eigen::VectorXcd x = m.partialPivLu().solve(b.cast<C>());
  return std::abs((c.cast<C>() * x)(0) + d(0, 0));
}

StateSpace iso2631_wf() {
  const double w1 = kTwoPi * 0.08, w2 = kTwoPi * 0.63, w4 = kTwoPi * 0.25, w5 = kTwoPi * 0.0625, w6 = kTwoPi * 0.1;
  const double q12 = 1.0 / std::sqrt(2.0), q4 = 0.86, q5 = 0.80, q6 = 0.80;
  const StateSpace hh = StateSpace::biquad(1.0, 0.0, 0.0, w1 / q12, w1 * w1);
  const StateSpace hl = StateSpace::biquad(0.0, 0.0, w2 * w2, w2 / q12, w2 * w2);
  const StateSpace ht = StateSpace::biquad(0.0, 0.0, w4 * w4, w4 / q4, w4 * w4);  // f3 = infinity
  // Upward step, unit gain at high frequency (|Wf| = 1.006 at 0.16 Hz, 0.116 at 0.63 Hz).
  const StateSpace hs = StateSpace::biquad(1.0, w5 / q5, w5 * w5, w6 / q6, w6 * w6);
  return hh.then(hl).then(ht).then(hs);
}

std::vector<double> simulate_zoh(const StateSpace& sys, const std::vector<double>& dt, const std::vector<double>& u,
                                 Eigen::VectorXd* final_state) {
  const Eigen::Index n = sys.a.rows();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<double> y(dt.size());
  double last_dt = -1.0;
  core::DiscreteSystem step;
  for (std::size_t k = 0; k < dt.size(); ++k) {
    if (dt[k] != last_dt) {  // tails and uniform series reuse the last exponential
      step = core::zero_order_hold(sys.a, sys.b, dt[k]);
      last_dt = dt[k];
    }
    x = step.phi * x + step.gamma * u[k];
    y[k] = (sys.c * x)(0) + sys.d(0, 0) * u[k];
  }
  if (final_state) *final_state = x;
  return y;
}

nlohmann::json metrics_json(const ComfortMetrics& m) {
  return {{"d_ms", m.d_ms},       {"d_ma", m.d_ma},       {"msdv", m.msdv},    {"msdv_iso_wf", m.msdv_iso_wf},
          {"peak_ax", m.peak_ax}, {"peak_ay", m.peak_ay}, {"peak_a", m.peak_a}};
}

}  // namespace calmride::planner
