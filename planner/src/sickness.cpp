#include "calmride/planner/sickness.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/enum_names.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace calmride::planner {
namespace {

constexpr std::array<core::EnumName<SicknessModel>, 2> model_names{
    {{"in1", SicknessModel::in1}, {"wada2018", SicknessModel::wada2018}}};

using V3 = Eigen::Vector3d;

// The model's 23 states.
struct State {
  V3 canal_low;   // p: tau_a low-pass of w (the first high-pass is w - p)
  V3 canal_high;  // q: tau_d low-pass of (w - p); sensed rotation w_s = w - p - q
  V3 sensed_vertical;    // v_s
  V3 internal_canal;     // x^
  V3 internal_vertical;  // v^_s
  V3 conflict_integral;  // x_vc
  V3 gravity;            // g in the head frame
  double lag1 = 0.0, lag2 = 0.0;  // the two first-order stages of 1 / (tau_I s + 1)^2 applied to H

  State operator+(const State& o) const {
    return {canal_low + o.canal_low,
            canal_high + o.canal_high,
            sensed_vertical + o.sensed_vertical,
            internal_canal + o.internal_canal,
            internal_vertical + o.internal_vertical,
            conflict_integral + o.conflict_integral,
            gravity + o.gravity,
            lag1 + o.lag1,
            lag2 + o.lag2};
  }
  State operator*(double h) const {
    return {canal_low * h,         canal_high * h, sensed_vertical * h, internal_canal * h, internal_vertical * h,
            conflict_integral * h, gravity * h,    lag1 * h,            lag2 * h};
  }
};

double conflict_level(const V3& conflict, double b) {
  const double r2 = conflict.squaredNorm() / (b * b);
  return r2 / (1.0 + r2);
}

State derivative(const State& x, const V3& f, const V3& w, const SicknessParams& m) {
  State d;
  const V3 high1 = w - x.canal_low;
  const V3 w_s = high1 - x.canal_high;  // tau_d tau_a s^2 / ((tau_d s + 1)(tau_a s + 1)) w
  d.canal_low = high1 / m.tau_a;
  d.canal_high = w_s / m.tau_d;
  d.sensed_vertical = (f - x.sensed_vertical) / m.tau - w_s.cross(x.sensed_vertical);
  const V3 w_hat_s = (x.internal_canal + m.k_w * w + m.k_wc * w_s) / (1.0 + m.k_wc);
  d.internal_canal = -(x.internal_canal + m.k_w * w + m.k_wc * (w_s - w_hat_s)) / m.tau_d;
  const V3 f_hat =
      (m.k_a * (f - x.gravity) + m.k_vc * x.conflict_integral + m.k_ac * (f - x.sensed_vertical + x.internal_vertical)) /
      (1.0 + m.k_ac);
  d.internal_vertical = (f_hat - x.internal_vertical) / m.tau - w_hat_s.cross(x.internal_vertical);
  d.conflict_integral = x.sensed_vertical - x.internal_vertical;
  d.gravity = -w.cross(x.gravity);
  d.lag1 = (conflict_level(x.sensed_vertical - x.internal_vertical, m.b) - x.lag1) / m.tau_i;
  d.lag2 = (x.lag1 - x.lag2) / m.tau_i;
  return d;
}

// Converged at rest under the first sample: no rotation sensed, both verticals on f0,
// gravity along f0, and the conflict integral holding the internal estimate on f0.
State rest_state(const V3& f0, const V3& w0, const SicknessParams& m) {
  State x;
  x.canal_low = w0;
  x.canal_high = V3::Zero();
  x.sensed_vertical = f0;
  x.internal_canal = -m.k_w * w0;
  x.internal_vertical = f0;
  x.gravity = f0.norm() > 0.0 ? V3(f0.normalized() * core::kGravity) : V3(0.0, 0.0, core::kGravity);
  x.conflict_integral = (f0 - m.k_a * (f0 - x.gravity)) / m.k_vc;
  return x;
}

// Central differences on a possibly non-uniform grid, one-sided at the ends.
template <class T>
std::vector<T> rate_of(const std::vector<double>& t, const std::vector<T>& x) {
  const std::size_t n = t.size();
  std::vector<T> d(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k == 0 ? 0 : k - 1, hi = std::min(k + 1, n - 1);
    d[k] = (x[hi] - x[lo]) / (t[hi] - t[lo]);
  }
  return d;
}

}  // namespace

SicknessModel parse_sickness_model(const std::string& text, const std::string& source) {
  return core::parse_enum(model_names, text, source, "sickness model");
}
const char* to_string(SicknessModel model) { return core::enum_name(model_names, model); }

SicknessParams SicknessParams::of(SicknessModel model) {
  // IN1 (Inoue, Liu & Wada 2023); the 2018 set differs in K_w, K_wc, K_ac and tau.
  SicknessParams p{0.1, 0.1, 10.0, 5.0, 0.5, 7.0, 190.0, 2.0, 0.5, 720.0, 85.0};
  if (model == SicknessModel::wada2018) p.k_w = 0.8, p.k_wc = 5.0, p.k_ac = 1.0, p.tau = 5.0;
  return p;
}

void HeadMotion::add(double time, const Eigen::Vector3d& f, const Eigen::Vector3d& w) {
  t.push_back(time);
  specific_force.push_back(f);
  angular_velocity.push_back(w);
}

HeadMotion repeat(const HeadMotion& motion, int n) {
  if (motion.size() < 2 || n <= 1) return motion;
  const double period = motion.t[1] - motion.t[0];
  const double lap = motion.t.back() - motion.t.front() + period;
  HeadMotion out;
  for (int i = 0; i < n; ++i)
    for (std::size_t k = 0; k < motion.size(); ++k)
      out.add(motion.t[k] + i * lap, motion.specific_force[k], motion.angular_velocity[k]);
  return out;
}

Eigen::Vector3d default_seat() { return {-0.2, -0.37, 0.65}; }

HeadMotion head_motion(const VehicleMotion& v, const Eigen::Vector3d& seat) {
  const std::size_t n = v.t.size();
  if (v.heading.size() != n || v.roll.size() != n || v.pitch.size() != n || v.yaw_rate.size() != n || v.acceleration.size() != n)
    throw std::invalid_argument("VehicleMotion: series differ in length");
  if (n < 2) throw std::invalid_argument("VehicleMotion: needs at least two samples");
  const std::vector<double> roll_rate = rate_of(v.t, v.roll), pitch_rate = rate_of(v.t, v.pitch);
  std::vector<V3> w(n);
  for (std::size_t k = 0; k < n; ++k) {
    // ZYX Euler rates to body rates.
    const double sr = std::sin(v.roll[k]), cr = std::cos(v.roll[k]), sp = std::sin(v.pitch[k]), cp = std::cos(v.pitch[k]);
    const double yr = v.yaw_rate[k];
    w[k] = {roll_rate[k] - yr * sp, pitch_rate[k] * cr + yr * cp * sr, -pitch_rate[k] * sr + yr * cp * cr};
  }
  const std::vector<V3> alpha = rate_of(v.t, w);
  HeadMotion out;
  for (std::size_t k = 0; k < n; ++k) {
    // Heading frame to body: R = Ry(pitch) Rx(roll); f = R^T (a + g z).
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(v.pitch[k], V3::UnitY()) * Eigen::AngleAxisd(v.roll[k], V3::UnitX())).toRotationMatrix();
    const V3 f_cog = r.transpose() * (v.acceleration[k] + V3(0.0, 0.0, core::kGravity));
    out.add(v.t[k], f_cog + alpha[k].cross(seat) + w[k].cross(w[k].cross(seat)), w[k]);
  }
  return out;
}

SicknessTrace predict_sickness(const HeadMotion& motion, const SicknessParams& m, double max_step) {
  const std::size_t n = motion.size();
  if (n < 2 || motion.specific_force.size() != n || motion.angular_velocity.size() != n)
    throw std::invalid_argument("predict_sickness: needs at least two samples of each input");
  if (!(max_step > 0.0)) throw std::invalid_argument("predict_sickness: max_step must be positive");
  SicknessTrace out;
  out.t = motion.t;
  out.msi.reserve(n), out.conflict.reserve(n), out.sensed_vertical.reserve(n), out.internal_vertical.reserve(n);
  State x = rest_state(motion.specific_force[0], motion.angular_velocity[0], m);
  auto record = [&] {
    out.msi.push_back(m.p * x.lag2);
    out.conflict.push_back((x.sensed_vertical - x.internal_vertical).norm());
    out.sensed_vertical.push_back(x.sensed_vertical);
    out.internal_vertical.push_back(x.internal_vertical);
  };
  record();
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double span = motion.t[k + 1] - motion.t[k];
    if (!(span > 0.0)) throw std::invalid_argument("predict_sickness: time must increase");
    const int steps = static_cast<int>(std::ceil(span / max_step - 1e-9));
    const double h = span / steps;
    const V3 f0 = motion.specific_force[k], df = (motion.specific_force[k + 1] - f0) / span;
    const V3 w0 = motion.angular_velocity[k], dw = (motion.angular_velocity[k + 1] - w0) / span;
    for (int i = 0; i < steps; ++i) {
      const double a = i * h, mid = a + 0.5 * h, b = a + h;
      const State k1 = derivative(x, f0 + a * df, w0 + a * dw, m);
      const State k2 = derivative(x + k1 * (0.5 * h), f0 + mid * df, w0 + mid * dw, m);
      const State k3 = derivative(x + k2 * (0.5 * h), f0 + mid * df, w0 + mid * dw, m);
      const State k4 = derivative(x + k3 * h, f0 + b * df, w0 + b * dw, m);
      x = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
      x.gravity *= core::kGravity / x.gravity.norm();  // a rotation keeps its length
    }
    record();
  }
  return out;
}

SicknessSummary summarise(const SicknessTrace& trace) {
  SicknessSummary s;
  if (trace.t.empty()) return s;
  s.msi_final = trace.msi.back();
  s.msi_peak = *std::max_element(trace.msi.begin(), trace.msi.end());
  s.duration = trace.t.back() - trace.t.front();
  for (int minutes : {10, 30, 60, 120}) {
    const double at = trace.t.front() + 60.0 * minutes;
    if (at > trace.t.back() + 1e-9) break;
    const auto hi = std::lower_bound(trace.t.begin(), trace.t.end(), at);
    const std::size_t j = static_cast<std::size_t>(hi - trace.t.begin());
    double value = trace.msi[j];
    if (j > 0 && trace.t[j] > at) {  // linear between the samples around it
      const double u = (at - trace.t[j - 1]) / (trace.t[j] - trace.t[j - 1]);
      value = trace.msi[j - 1] + u * (trace.msi[j] - trace.msi[j - 1]);
    }
    s.msi_at_min.emplace_back(minutes, value);
  }
  return s;
}

}  // namespace calmride::planner
