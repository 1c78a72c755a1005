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
  V3 canal_low;                   // p: tau_a low-pass of w (the first high-pass is w - p)
  V3 canal_high;                  // q: tau_d low-pass of (w - p); sensed rotation w_s = w - p - q
  V3 sensed_vertical;             // v_s
  V3 internal_canal;              // x^
  V3 internal_vertical;           // v^_s
  V3 conflict_integral;           // x_vc
  V3 gravity;                     // g in the head frame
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
    return {canal_low * h,
            canal_high * h,
            sensed_vertical * h,
            internal_canal * h,
            internal_vertical * h,
            conflict_integral * h,
            gravity * h,
            lag1 * h,
            lag2 * h};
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
  const V3 f_hat = (m.k_a * (f - x.gravity) + m.k_vc * x.conflict_integral +
                    m.k_ac * (f - x.sensed_vertical + x.internal_vertical)) /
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

Eigen::Vector3d default_seat() { return {-0.2, -0.37, 0.65}; }

HeadMotion head_motion(const VehicleMotion& v, const Eigen::Vector3d& seat) {
  const std::size_t n = v.t.size();
  if (v.roll.size() != n || v.pitch.size() != n || v.yaw_rate.size() != n || v.acceleration.size() != n)
    throw std::invalid_argument("VehicleMotion: series differ in length");
  if (n < 2) throw std::invalid_argument("VehicleMotion: needs at least two samples");
  const std::vector<double> roll_rate = rate_of(v.t, v.roll), pitch_rate = rate_of(v.t, v.pitch);
  std::vector<V3> w(n);
  for (std::size_t k = 0; k < n; ++k) {
    // ZYX Euler rates to body rates.
    const double sr = std::sin(v.roll[k]), cr = std::cos(v.roll[k]), sp = std::sin(v.pitch[k]),
                 cp = std::cos(v.pitch[k]);
    const double yr = v.yaw_rate[k];
    w[k] = {roll_rate[k] - yr * sp, pitch_rate[k] * cr + yr * cp * sr, -pitch_rate[k] * sr + yr * cp * cr};
  }
  const std::vector<V3> alpha = rate_of(v.t, w);
  HeadMotion out;
  for (std::size_t k = 0; k < n; ++k) {
    // Heading frame to body: R = Ry(pitch) Rx(roll); f = R^T (a + g z).
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd(v.pitch[k], V3::UnitY()) * Eigen::AngleAxisd(v.roll[k], V3::UnitX())).toRotationMatrix();
    const V3 f_cog = r.transpose() * (v.acceleration[k] + V3(0.0, 0.0, core::kGravity));
    out.add(v.t[k], f_cog + alpha[k].cross(seat) + w[k].cross(w[k].cross(seat)), w[k]);
  }
  return out;
}

VehicleMotion planned_motion(const Plan& plan, double period) {
  if (plan.rows.size() < 2) throw std::invalid_argument("planned_motion: a plan needs two rows");
  VehicleMotion m;
  const double start = plan.rows.front().t, end = plan.rows.back().t;
  std::size_t k = 0;
  for (long j = 0;; ++j) {
    const double t = std::min(start + static_cast<double>(j) * period, end);
    while (k + 2 < plan.rows.size() && plan.rows[k + 1].t <= t) ++k;
    const PlanRow &r = plan.rows[k], &next = plan.rows[k + 1];
    const double v_mean = 0.5 * (r.v + next.v);
    m.t.push_back(t);
    m.roll.push_back(0.0), m.pitch.push_back(0.0);
    m.yaw_rate.push_back(v_mean * r.curvature);
    m.acceleration.emplace_back(r.ax, r.ay, 0.0);
    if (t >= end) break;
  }
  return m;
}

VehicleMotion planar_motion(const std::vector<double>& t, const std::vector<double>& heading,
                            const std::vector<double>& ax, const std::vector<double>& ay) {
  const std::size_t n = t.size();
  if (heading.size() != n || ax.size() != n || ay.size() != n)
    throw std::invalid_argument("planar_motion: series differ in length");
  if (n < 2) throw std::invalid_argument("planar_motion: needs at least two samples");
  std::vector<double> unwrapped(heading);
  for (std::size_t k = 1; k < n; ++k)
    unwrapped[k] = unwrapped[k - 1] + std::remainder(heading[k] - heading[k - 1], core::kTwoPi);
  VehicleMotion m;
  m.t = t, m.yaw_rate = rate_of(t, unwrapped);
  m.roll.assign(n, 0.0), m.pitch.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) m.acceleration.emplace_back(ax[k], ay[k], 0.0);
  return m;
}

SicknessTrace predict_sickness(const HeadMotion& motion, const SicknessParams& m, const SicknessIntegration& in) {
  const std::size_t n = motion.size();
  if (n < 2 || motion.specific_force.size() != n || motion.angular_velocity.size() != n)
    throw std::invalid_argument("predict_sickness: needs at least two samples of each input");
  if (!(in.max_step > 0.0) || in.laps < 1 || !(in.record_period >= 0.0))
    throw std::invalid_argument(
        "predict_sickness: max_step must be positive, laps at least 1, record_period non-negative");
  for (std::size_t k = 0; k + 1 < n; ++k)
    if (!(motion.t[k + 1] > motion.t[k])) throw std::invalid_argument("predict_sickness: time must increase");
  const double lap_length = motion.t.back() - motion.t.front() + (motion.t[1] - motion.t[0]);
  SicknessTrace out;
  const double total = lap_length * in.laps;
  const std::size_t expected = in.record_period > 0.0
                                   ? static_cast<std::size_t>(std::min(total / in.record_period, 1e7)) + 2
                                   : n * static_cast<std::size_t>(in.laps);
  out.t.reserve(expected), out.msi.reserve(expected), out.conflict.reserve(expected);
  out.sensed_vertical.reserve(expected), out.internal_vertical.reserve(expected);
  State x = rest_state(motion.specific_force[0], motion.angular_velocity[0], m);
  double next_record = motion.t.front();
  auto record = [&](double t, bool last) {
    if (t < next_record - 1e-9 && !last) return;
    next_record = t + in.record_period;
    out.t.push_back(t);
    out.msi.push_back(m.p * x.lag2);
    out.conflict.push_back((x.sensed_vertical - x.internal_vertical).norm());
    out.sensed_vertical.push_back(x.sensed_vertical);
    out.internal_vertical.push_back(x.internal_vertical);
  };
  // Inputs linear from sample a to sample b over `span` s, in RK4 sub-steps.
  auto advance = [&](std::size_t a, std::size_t b, double span) {
    const int steps = static_cast<int>(std::ceil(span / in.max_step - 1e-9));
    const double h = span / steps;
    const V3 f0 = motion.specific_force[a], df = (motion.specific_force[b] - f0) / span;
    const V3 w0 = motion.angular_velocity[a], dw = (motion.angular_velocity[b] - w0) / span;
    for (int i = 0; i < steps; ++i) {
      const double start = i * h, mid = start + 0.5 * h, end = start + h;
      const State k1 = derivative(x, f0 + start * df, w0 + start * dw, m);
      const State k2 = derivative(x + k1 * (0.5 * h), f0 + mid * df, w0 + mid * dw, m);
      const State k3 = derivative(x + k2 * (0.5 * h), f0 + mid * df, w0 + mid * dw, m);
      const State k4 = derivative(x + k3 * h, f0 + end * df, w0 + end * dw, m);
      x = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
      x.gravity *= core::kGravity / x.gravity.norm();  // a rotation keeps its length
    }
  };
  record(motion.t.front(), false);
  for (int lap = 0; lap < in.laps; ++lap) {
    const double offset = lap * lap_length;
    if (lap > 0) {  // from the previous lap's last sample to this one's first
      advance(n - 1, 0, motion.t[1] - motion.t[0]);
      record(motion.t.front() + offset, false);
    }
    for (std::size_t k = 0; k + 1 < n; ++k) {
      advance(k, k + 1, motion.t[k + 1] - motion.t[k]);
      record(motion.t[k + 1] + offset, lap + 1 == in.laps && k + 2 == n);
    }
  }
  return out;
}

SicknessTrace predict_sickness(const VehicleMotion& motion, const SicknessOptions& options,
                               const SicknessIntegration& integration) {
  return predict_sickness(head_motion(motion, options.seat), SicknessParams::of(options.model), integration);
}

double final_msi(const VehicleMotion& motion, const SicknessOptions& options, int laps) {
  SicknessIntegration integration;
  integration.laps = laps;
  integration.record_period = 1e300;  // the first and the last sample only
  return predict_sickness(motion, options, integration).msi.back();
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
