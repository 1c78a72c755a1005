#pragma once
// Frequency-weighted comfort metrics on any time-stamped acceleration series.
//
// Band-pass weighting per axis: H(s) = K s / ((tau1 s + 1)(tau2 s + 1)) with
// K = tau1 + tau2, which makes the peak gain (at w = 1/sqrt(tau1 tau2)) exactly 1
// (the paper's filter has K = 1 and a peak gain of 1/(tau1 + tau2)).
// Realisation (the paper's, with its A matrix typo fixed):
//   A = [[-1/tau1 - 1/tau2, 1], [-1/(tau1 tau2), 0]], B = [K/(tau1 tau2), 0]^T, C = [1, 0].
// Discretisation: exact zero-order hold per step of length dt, through the
// eigen-decomposition A = P diag(l1, l2) P^-1 computed once (l = -1/tau).
#include "calmride/core/fields.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

namespace calmride::planner {

class BandPassFilter {
 public:
  // Time constants in seconds; throws std::invalid_argument if either is not
  // positive or they are (nearly) equal, where A has a repeated eigenvalue.
  // normalise = false keeps the paper's K = 1 (peak gain 1 / (tau1 + tau2)).
  BandPassFilter(double tau1, double tau2, bool normalise = true);
  // Corner frequencies in Hz: high-pass corner f_low < low-pass corner f_high.
  static BandPassFilter from_band(double f_low_hz, double f_high_hz, bool normalise = true);

  double tau1() const { return tau1_; }
  double tau2() const { return tau2_; }
  double gain() const { return gain_; }  // K
  Eigen::Matrix2d a_matrix() const;
  Eigen::Vector2d b_vector() const;
  // |H(j w)|, w in rad/s.
  double magnitude(double omega) const;

  // x_next = Phi(dt) x + Gamma(dt) u, written so it also works for
  // automatic-differentiation scalars: Phi = sum_m e^{l_m dt} M_m,
  // Gamma = sum_m (e^{l_m dt} - 1) G_m.
  template <class T>
  void step(const T x[2], const T& u, const T& dt, T next[2]) const {
    using std::exp;
    const T e[2] = {exp(lambda_[0] * dt), exp(lambda_[1] * dt)};
    for (int i = 0; i < 2; ++i) {
      next[i] = T(0.0);
      for (int m = 0; m < 2; ++m)
        next[i] =
            next[i] + e[m] * (modes_[m](i, 0) * x[0] + modes_[m](i, 1) * x[1] + input_[m](i) * u) - input_[m](i) * u;
    }
  }
  Eigen::Matrix2d transition(double dt) const;  // Phi(dt)
  Eigen::Vector2d input_gain(double dt) const;  // Gamma(dt)
  // The decomposition used by step(): eigenvalue l_m, M_m and G_m.
  double eigenvalue(int m) const { return lambda_[m]; }
  const Eigen::Matrix2d& mode(int m) const { return modes_[m]; }
  const Eigen::Vector2d& input_mode(int m) const { return input_[m]; }

 private:
  double tau1_, tau2_, gain_;
  double lambda_[2];
  Eigen::Matrix2d modes_[2];  // M_m = P e_m e_m^T P^-1
  Eigen::Vector2d input_[2];  // G_m = M_m B / l_m
};

struct ComfortSettings {
  // Band edges in Hz. Defaults (assumptions, the paper does not publish its
  // time constants): lateral 0.0315-0.2 Hz (Donohew & Griffin 2004), longitudinal
  // 0.08-0.63 Hz (the band limits of ISO 2631-1 Wf).
  core::Band longitudinal_band_hz{0.08, 0.63};
  core::Band lateral_band_hz{0.0315, 0.2};
  // Zero-input tail after the last step: duration and step, s (the paper's 30 s at 0.2 s).
  double tail_duration = 30.0, tail_step = 0.2;
  // Unit peak gain (K = tau1 + tau2); false reproduces the paper's K = 1.
  bool normalise_gain = true;

  BandPassFilter longitudinal_filter() const;
  BandPassFilter lateral_filter() const;
  int tail_steps() const;
};
// The fields as read from and written to JSON, under "comfort".
template <class Self, class Visitor, core::FieldsOf<Self, ComfortSettings> = 0>
void visit_fields(Self& c, Visitor&& v) {
  using core::Rule;
  v("comfort.longitudinal_band_hz", c.longitudinal_band_hz);
  v("comfort.lateral_band_hz", c.lateral_band_hz);
  v("comfort.tail_duration", c.tail_duration, Rule::non_negative);
  v("comfort.tail_step", c.tail_step, Rule::positive);
  v("comfort.normalise_gain", c.normalise_gain);
}
// Throws calmride::InputError naming `source` and the field.
void validate(const ComfortSettings& settings, const std::string& source);

// Tail cost x^T Q x: sum over the tail steps j of (C Phi(h)^j x)^2 h.
Eigen::Matrix2d tail_quadratic_form(const BandPassFilter& filter, double tail_step, int tail_steps);

// Piecewise-constant accelerations: step k lasts dt[k] with ax[k], ay[k] (m/s^2).
struct AccelerationSeries {
  std::vector<double> dt, ax, ay;
};

struct FilterStates {
  Eigen::Vector2d longitudinal = Eigen::Vector2d::Zero();
  Eigen::Vector2d lateral = Eigen::Vector2d::Zero();
};

struct ComfortMetrics {
  double d_ms = 0.0;  // m^2/s^3: motion part + tail
  double d_ms_motion = 0.0;
  double d_ms_tail = 0.0;
  double d_ma = 0.0;                                  // m^2/s^3
  double msdv = 0.0;                                  // m/s^1.5, sqrt(d_ms)
  double msdv_iso_wf = 0.0;                           // m/s^1.5, ISO 2631-1 Wf weighting, same sampling and tail
  double peak_ax = 0.0, peak_ay = 0.0, peak_a = 0.0;  // m/s^2, absolute
  double travel_time = 0.0;                           // s
  std::vector<double> ax_w, ay_w;                     // band-pass output at the end of each step
  FilterStates final_states;
};

// D_MS uses the band-pass output at the end of each step times the step
// length (the paper's rule) plus the zero-input tail. D_MA = sum (ax^2+ay^2) dt.
ComfortMetrics evaluate_comfort(const AccelerationSeries& series, const ComfortSettings& settings,
                                const FilterStates& initial = {});
// The metrics every report writes: d_ms, d_ma, msdv, msdv_iso_wf, peak_ax, peak_ay, peak_a.
nlohmann::json metrics_json(const ComfortMetrics& m);

// A linear time-invariant single-input single-output system in state space,
// discretised exactly under zero-order hold (matrix exponential of the augmented system).
struct StateSpace {
  Eigen::MatrixXd a, b, c, d;  // b: n x 1, c: 1 x n, d: 1 x 1
  // Series connection: first `this`, then `next`.
  StateSpace then(const StateSpace& next) const;
  // H(s) = (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0).
  static StateSpace biquad(double b2, double b1, double b0, double a1, double a0);
  double magnitude(double omega) const;  // |H(j w)|
};

// ISO 2631-1 frequency weighting Wf (motion sickness): Hh Hl Ht Hs with
// f1 0.08, f2 0.63, f4 0.25, Q4 0.86, f5 0.0625, Q5 0.80, f6 0.1, Q6 0.80 Hz.
StateSpace iso2631_wf();

// Simulates a StateSpace under zero-order hold; returns the output at the end of each step.
std::vector<double> simulate_zoh(const StateSpace& system, const std::vector<double>& dt, const std::vector<double>& u,
                                 Eigen::VectorXd* final_state = nullptr);

}  // namespace calmride::planner
