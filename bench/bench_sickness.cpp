// The sickness model's cost and its validation table.
//   bench_sickness            time for 2 h of motion at 100 Hz (best of 5), and
//                             the 2 h vertical-oscillation cases against the published data
#include "calmride/core/constants.hpp"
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
    m.add(k * dt, {0.0, 0.0, core::kGravity + amplitude * std::sin(core::kTwoPi * hz * k * dt)}, Eigen::Vector3d::Zero());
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
  std::printf("2 h at 100 Hz (%zu samples): %.3f s (goal <= 0.2 s, %.0fx real time); MSI %.2f %%\n", two_hours.size(), best,
              7200.0 / best, msi);
  SicknessIntegration fine_steps;
  fine_steps.max_step = 0.001;
  const double fine = predict_sickness(vertical(0.234, 0.2, 7200.0, 0.001), SicknessParams::of(SicknessModel::in1), fine_steps).msi.back();
  std::printf("same at 1000 Hz and 1 ms steps: MSI %.3f %% (difference %.3f %%-points)\n\n", fine, fine - msi);

  struct Case {
    double rms_g, hz, published;
  };
  std::printf("| vertical, g rms | Hz | published, %% sick at 2 h | IN1 | wada2018 |\n|---|---|---|---|---|\n");
  for (const Case c : {Case{0.234, 0.2, 71}, {0.17, 0.18, 60}, {0.333, 0.25, 69}, {0.222, 0.5, 14}, {0.555, 0.5, 42}, {0.111, 0.167, 30}}) {
    const HeadMotion m = vertical(c.rms_g, c.hz, 7200.0, 0.01);
    std::printf("| %.3f | %.3g | %.0f | %.1f | %.1f |\n", c.rms_g, c.hz, c.published,
                predict_sickness(m, SicknessParams::of(SicknessModel::in1)).msi.back(),
                predict_sickness(m, SicknessParams::of(SicknessModel::wada2018)).msi.back());
  }
}
