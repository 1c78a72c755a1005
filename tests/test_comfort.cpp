// Comfort metrics against independent references: the matrix exponential, fine
// Runge-Kutta integration, steady-state sinusoid gains, explicit simulation.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/core/input_error.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>
#include <gtest/gtest.h>

#include <cmath>

using namespace calmride;
using namespace calmride::planner;

namespace {
constexpr double kPi = 3.14159265358979323846;

// x' = A x + B u with u constant, integrated by RK4 with many small steps.
Eigen::Vector2d rk4(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, Eigen::Vector2d x, double u, double t, int n) {
  const double h = t / n;
  auto f = [&](const Eigen::Vector2d& s) { return Eigen::Vector2d(a * s + b * u); };
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

StateSpace as_state_space(const BandPassFilter& f) {
  StateSpace s;
  s.a = f.a_matrix();
  s.b = f.b_vector();
  s.c = Eigen::RowVector2d(1.0, 0.0);
  s.d = Eigen::MatrixXd::Zero(1, 1);
  return s;
}
}  // namespace

TEST(BandPass, RealisationIsTheCorrectedPaperMatrix) {
  const BandPassFilter f(5.0, 0.8);
  Eigen::Matrix2d expected;
  expected << -1.0 / 5.0 - 1.0 / 0.8, 1.0, -1.0 / 4.0, 0.0;
  EXPECT_TRUE(f.a_matrix().isApprox(expected, 1e-15));
  EXPECT_NEAR(f.b_vector()(0), 5.8 / 4.0, 1e-15);
}

TEST(BandPass, UnitGainAtTheBandCentre) {
  for (const auto& [lo, hi] : {std::pair{0.0315, 0.2}, std::pair{0.08, 0.63}}) {
    const BandPassFilter f = BandPassFilter::from_band(lo, hi);
    EXPECT_NEAR(f.magnitude(2.0 * kPi * std::sqrt(lo * hi)), 1.0, 1e-12);
    EXPECT_LT(f.magnitude(2.0 * kPi * lo * 0.1), 0.2);
    EXPECT_LT(f.magnitude(2.0 * kPi * hi * 10.0), 0.2);
  }
}

TEST(BandPass, UnnormalisedFilterIsThePapersWithPeakGainOneOverTauSum) {
  const BandPassFilter f(5.0, 0.8, false);
  EXPECT_EQ(f.gain(), 1.0);
  EXPECT_NEAR(f.magnitude(1.0 / std::sqrt(4.0)), 1.0 / 5.8, 1e-12);
  const BandPassFilter n(5.0, 0.8);
  for (double w : {0.01, 0.5, 3.0}) EXPECT_NEAR(n.magnitude(w), 5.8 * f.magnitude(w), 1e-12);
}

TEST(BandPass, DiagonalisedZohEqualsMatrixExponential) {
  const BandPassFilter f = BandPassFilter::from_band(0.0315, 0.2);
  const Eigen::Matrix2d a = f.a_matrix();
  for (double dt : {0.01, 0.2, 1.3, 7.0}) {
    const Eigen::Matrix2d phi = (a * dt).exp();
    EXPECT_TRUE(f.transition(dt).isApprox(phi, 1e-12)) << dt;
    const Eigen::Vector2d gamma = a.inverse() * (phi - Eigen::Matrix2d::Identity()) * f.b_vector();
    EXPECT_TRUE(f.input_gain(dt).isApprox(gamma, 1e-12)) << dt;
  }
}

TEST(BandPass, ZohStepEqualsFineStepReference) {
  const BandPassFilter f = BandPassFilter::from_band(0.08, 0.63);
  const Eigen::Vector2d x0(0.3, -0.2);
  for (double dt : {0.05, 0.7, 3.0}) {
    double x[2] = {x0(0), x0(1)}, next[2];
    f.step(x, 1.7, dt, next);
    const Eigen::Vector2d reference = rk4(f.a_matrix(), f.b_vector(), x0, 1.7, dt, 20000);
    EXPECT_NEAR(next[0], reference(0), 1e-10);
    EXPECT_NEAR(next[1], reference(1), 1e-10);
  }
}

TEST(BandPass, SinusoidReachesTheSteadyStateGain) {
  for (const auto& [lo, hi] : {std::pair{0.0315, 0.2}, std::pair{0.08, 0.63}}) {
    const BandPassFilter f = BandPassFilter::from_band(lo, hi);
    for (double hz : {0.05, 0.15, 0.4}) {
      const double w = 2.0 * kPi * hz, dt = 0.002;
      double x[2] = {0.0, 0.0}, peak = 0.0;
      const int n = static_cast<int>(200.0 / dt);  // > 30 time constants of the slowest pole
      for (int i = 0; i < n; ++i) {
        const double u = std::sin(w * (i + 0.5) * dt);  // midpoint hold: no half-step phase lag
        double next[2];
        f.step(x, u, dt, next);
        x[0] = next[0], x[1] = next[1];
        if (i * dt > 150.0) peak = std::max(peak, std::abs(x[0]));
      }
      EXPECT_NEAR(peak, f.magnitude(w), 2e-3 * f.magnitude(w) + 1e-4)
          << lo << "-" << hi << " Hz band at " << hz << " Hz";
    }
  }
}

TEST(BandPass, RepeatedEigenvalueIsRejected) {
  EXPECT_THROW(BandPassFilter(1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(BandPassFilter(0.0, 1.0), std::invalid_argument);
  ComfortSettings s;
  s.lateral_band_hz = {0.1, 0.1};
  try {
    validate(s, "opts.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "comfort.lateral_band_hz");
    EXPECT_NE(std::string(e.what()).find("repeated eigenvalue"), std::string::npos);
  }
}

TEST(BandPass, TailQuadraticFormEqualsExplicitSimulation) {
  const BandPassFilter f = BandPassFilter::from_band(0.0315, 0.2);
  const Eigen::Matrix2d q = tail_quadratic_form(f, 0.2, 150);
  const Eigen::Vector2d x0(0.8, -0.35);
  double x[2] = {x0(0), x0(1)}, sum = 0.0;
  for (int j = 0; j < 150; ++j) {
    double next[2];
    f.step(x, 0.0, 0.2, next);
    x[0] = next[0], x[1] = next[1];
    sum += x[0] * x[0] * 0.2;
  }
  EXPECT_NEAR(x0.dot(q * x0), sum, 1e-12 * sum);
  EXPECT_NEAR(q(0, 1), q(1, 0), 1e-15);
}

TEST(Comfort, MetricsMatchASecondImplementation) {
  // A variable-step series through the diagonalised filter and through the
  // generic matrix-exponential state-space simulation must agree.
  AccelerationSeries s;
  for (int k = 0; k < 300; ++k) {
    s.dt.push_back(0.1 + 0.05 * std::sin(0.1 * k));
    s.ax.push_back(std::sin(0.05 * k));
    s.ay.push_back(2.0 * std::cos(0.03 * k));
  }
  const ComfortSettings settings;
  const ComfortMetrics m = evaluate_comfort(s, settings);
  const std::vector<double> ref_x = simulate_zoh(as_state_space(settings.longitudinal_filter()), s.dt, s.ax);
  const std::vector<double> ref_y = simulate_zoh(as_state_space(settings.lateral_filter()), s.dt, s.ay);
  double d_ms = 0.0, d_ma = 0.0;
  for (std::size_t k = 0; k < s.dt.size(); ++k) {
    EXPECT_NEAR(m.ax_w[k], ref_x[k], 1e-10);
    EXPECT_NEAR(m.ay_w[k], ref_y[k], 1e-10);
    d_ms += (ref_x[k] * ref_x[k] + ref_y[k] * ref_y[k]) * s.dt[k];
    d_ma += (s.ax[k] * s.ax[k] + s.ay[k] * s.ay[k]) * s.dt[k];
  }
  EXPECT_NEAR(m.d_ms_motion, d_ms, 1e-9 * d_ms);
  EXPECT_NEAR(m.d_ma, d_ma, 1e-12 * d_ma);
  EXPECT_NEAR(m.d_ms, m.d_ms_motion + m.d_ms_tail, 1e-12);
  EXPECT_GT(m.d_ms_tail, 0.0);
  EXPECT_NEAR(m.msdv, std::sqrt(m.d_ms), 1e-12);
}

TEST(Comfort, ConstantAccelerationHasAnalyticDma) {
  AccelerationSeries s{{1.0, 2.0, 0.5}, {1.0, 1.0, 1.0}, {2.0, 2.0, 2.0}};
  const ComfortMetrics m = evaluate_comfort(s, ComfortSettings{});
  EXPECT_NEAR(m.d_ma, 5.0 * 3.5, 1e-12);
  EXPECT_NEAR(m.travel_time, 3.5, 1e-15);
  EXPECT_NEAR(m.peak_a, std::sqrt(5.0), 1e-15);
}

TEST(IsoWf, GainsMatchTheStandard) {
  const StateSpace wf = iso2631_wf();
  EXPECT_NEAR(wf.magnitude(2.0 * kPi * 0.16), 1.006, 0.003);
  EXPECT_NEAR(wf.magnitude(2.0 * kPi * 0.63), 0.116, 0.002);
  EXPECT_LT(wf.magnitude(2.0 * kPi * 0.01), 0.01);
  EXPECT_LT(wf.magnitude(2.0 * kPi * 3.0), 0.01);
}

TEST(IsoWf, TimeDomainSinusoidMatchesTheMagnitude) {
  const StateSpace wf = iso2631_wf();
  const double w = 2.0 * kPi * 0.16, dt = 0.01;
  std::vector<double> steps(40000, dt), u(40000);
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = std::sin(w * (double(i) + 0.5) * dt);
  const std::vector<double> y = simulate_zoh(wf, steps, u);
  double peak = 0.0;
  for (std::size_t i = 30000; i < y.size(); ++i) peak = std::max(peak, std::abs(y[i]));
  EXPECT_NEAR(peak, wf.magnitude(w), 2e-3);
}

TEST(PlannerOptions, FieldListRoundTripsAndNamesBadFields) {
  PlannerOptions changed;
  changed.comfort.lateral_band_hz = {0.05, 0.4};
  changed.comfort.tail_duration = 12.0;
  changed.comfort.normalise_gain = false;
  changed.solver.max_iterations = 77;
  changed.target_time_tolerance = 0.2;
  const nlohmann::json j = core::fields_json(changed);
  EXPECT_EQ(j["comfort"]["lateral_band_hz"], nlohmann::json::array({0.05, 0.4}));
  EXPECT_EQ(j["solver"]["max_iterations"], 77);
  PlannerOptions read;
  apply_options_json(j, "opts.json", read);
  EXPECT_EQ(core::fields_json(read), j);
  auto field_of = [](const nlohmann::json& doc) {
    PlannerOptions o;
    try {
      apply_options_json(doc, "opts.json", o);
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "opts.json");
      return e.field();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of({{"solver", {{"max_iterations", 0}}}}), "solver.max_iterations");
  EXPECT_EQ(field_of({{"comfort", {{"longitudinal_band_hz", {0.3}}}}}), "comfort.longitudinal_band_hz");
  EXPECT_EQ(field_of({{"comfort", {{"lateral_band_hz", {0.3, 0.1}}}}}), "comfort.lateral_band_hz");
  EXPECT_EQ(field_of({{"comfort", {{"tail_step", -1}}}}), "comfort.tail_step");
  EXPECT_EQ(field_of({{"comfort", {{"tail_stepp", 1}}}}), "comfort.tail_stepp");
  EXPECT_EQ(field_of({{"target_time_tolerance", 0}}), "target_time_tolerance");
  // Out of range for an int, and a tail whose step count would overflow one.
  EXPECT_EQ(field_of(nlohmann::json::parse(R"({"solver": {"max_iterations": 18446744073709551615}})")),
            "solver.max_iterations");
  EXPECT_EQ(field_of({{"solver", {{"max_iterations", -5}}}}), "solver.max_iterations");
  EXPECT_EQ(field_of({{"comfort", {{"tail_duration", 858993459.4}}}}), "comfort.tail_step");
  EXPECT_EQ(field_of({{"comfort", {{"tail_duration", 429496729.6}}}}), "comfort.tail_step");
}
