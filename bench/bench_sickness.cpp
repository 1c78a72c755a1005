// The sickness model's cost and its validation table.
//   bench_sickness            time for 2 h of motion at 100 Hz (best of 5), the 2 h
//                             vertical-oscillation cases against the published data, and
//                             the model's small-signal weighting of horizontal acceleration
//                             against the planner's band-pass filters
#include "calmride/core/constants.hpp"
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/sickness.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

using namespace calmride;
using namespace calmride::planner;

namespace {

HeadMotion vertical(double rms_g, double hz, double duration, double dt) {
  HeadMotion m;
  const double amplitude = rms_g * core::kGravity * std::sqrt(2.0);
  for (int k = 0; k * dt <= duration + 1e-9; ++k)
    m.add(k * dt, {0.0, 0.0, core::kGravity + amplitude * std::sin(core::kTwoPi * hz * k * dt)},
          Eigen::Vector3d::Zero());
  return m;
}

}  // namespace

int main() {
  const HeadMotion two_hours = vertical(0.234, 0.2, 7200.0, 0.01);
  double best = 1e9, msi = 0.0;
  for (int i = 0; i < 5; ++i) {
    const auto start = std::chrono::steady_clock::now();
    msi = predict_sickness(two_hours, SicknessParams::of(SicknessModel::in1)).msi.back();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::printf("2 h at 100 Hz (%zu samples): %.3f s (goal <= 0.2 s, %.0fx real time); MSI %.2f %%\n", two_hours.size(),
              best, 7200.0 / best, msi);
  SicknessIntegration fine_steps;
  fine_steps.max_step = 0.001;
  const double fine =
      predict_sickness(vertical(0.234, 0.2, 7200.0, 0.001), SicknessParams::of(SicknessModel::in1), fine_steps)
          .msi.back();
  std::printf("same at 1000 Hz and 1 ms steps: MSI %.4f %% (difference %.4f %%-points)\n", fine, fine - msi);
  // Rotation alone: roll 10 deg at 0.2 Hz for 2 h, the head on the roll axis.
  auto roll = [](double dt) {
    HeadMotion m;
    const double amplitude = 10.0 * core::kDegree, w = core::kTwoPi * 0.2;
    for (int k = 0; k * dt <= 7200.0 + 1e-9; ++k) {
      const double t = k * dt, phi = amplitude * std::sin(w * t);
      m.add(t, core::kGravity * Eigen::Vector3d(0.0, std::sin(phi), std::cos(phi)),
            {amplitude * w * std::cos(w * t), 0.0, 0.0});
    }
    return m;
  };
  const double roll_coarse = predict_sickness(roll(0.01), SicknessParams::of(SicknessModel::in1)).msi.back();
  const double roll_fine = predict_sickness(roll(0.001), SicknessParams::of(SicknessModel::in1), fine_steps).msi.back();
  std::printf("roll 10 deg at 0.2 Hz, 2 h: MSI %.3f %% at 0.01 s, %.3f %% at 0.001 s\n\n", roll_coarse, roll_fine);

  struct Case {
    double rms_g, hz, published;
  };
  std::printf("| vertical, g rms | Hz | published, %% sick at 2 h | IN1 | wada2018 |\n|---|---|---|---|---|\n");
  for (const Case c : {Case{0.234, 0.2, 71},
                       {0.17, 0.18, 60},
                       {0.333, 0.25, 69},
                       {0.222, 0.5, 14},
                       {0.555, 0.5, 42},
                       {0.111, 0.167, 30}}) {
    const HeadMotion m = vertical(c.rms_g, c.hz, 7200.0, 0.01);
    std::printf("| %.3f | %.3g | %.0f | %.1f | %.1f |\n", c.rms_g, c.hz, c.published,
                predict_sickness(m, SicknessParams::of(SicknessModel::in1)).msi.back(),
                predict_sickness(m, SicknessParams::of(SicknessModel::wada2018)).msi.back());
  }

  // Small signals: H ~ (|dv| / b)^2, so MSI grows with the integral of |dv|^2, a
  // quadratic dose like D_MS whose frequency weighting is the conflict gain |dv| / |a|.
  std::printf(
      "\n| Hz | conflict gain, IN1 | lateral band-pass | longitudinal band-pass | ISO 2631-1 Wf "
      "|\n|---|---|---|---|---|\n");
  const planner::ComfortSettings comfort;
  const planner::BandPassFilter lateral = comfort.lateral_filter(), longitudinal = comfort.longitudinal_filter();
  const planner::StateSpace wf = planner::iso2631_wf();
  for (double hz : {0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8, 1.0}) {
    const double periods = std::max(40.0, 400.0 * hz), amplitude = 0.1, w = core::kTwoPi * hz;
    HeadMotion m;
    for (int k = 0; k * 0.01 <= periods / hz; ++k)
      m.add(k * 0.01, {amplitude * std::sin(w * k * 0.01), 0.0, core::kGravity}, Eigen::Vector3d::Zero());
    const SicknessTrace tr = predict_sickness(m, SicknessParams::of(SicknessModel::in1));
    double peak = 0.0;  // over the last quarter, after the transient
    for (std::size_t k = 3 * tr.conflict.size() / 4; k < tr.conflict.size(); ++k) peak = std::max(peak, tr.conflict[k]);
    std::printf("| %.2f | %.3f | %.3f | %.3f | %.3f |\n", hz, peak / amplitude, lateral.magnitude(w),
                longitudinal.magnitude(w), wf.magnitude(w));
  }
}
