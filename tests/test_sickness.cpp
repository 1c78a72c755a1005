// The subjective vertical conflict model against published vertical-oscillation
// sickness data, its symmetries, step-size independence and ISO 2631-1.
#include "calmride/planner/sickness.hpp"
#include "calmride/planner/comfort.hpp"

#include "calmride/core/constants.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace calmride;
using namespace calmride::planner;

namespace {

// Sinusoidal translation along `axis` at `rms_g` (g rms) and `hz`, for `duration` s at `dt`.
HeadMotion oscillation(const Eigen::Vector3d& axis, double rms_g, double hz, double duration, double dt) {
  HeadMotion m;
  const double amplitude = rms_g * core::kGravity * std::sqrt(2.0);
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    m.add(t, Eigen::Vector3d(0, 0, core::kGravity) + axis * amplitude * std::sin(core::kTwoPi * hz * t),
          Eigen::Vector3d::Zero());
  }
  return m;
}

double msi_after(const HeadMotion& m, SicknessModel model = SicknessModel::in1, double max_step = 0.01) {
  SicknessIntegration integration;
  integration.max_step = max_step;
  return predict_sickness(m, SicknessParams::of(model), integration).msi.back();
}

// ISO 2631-1 Annex D: MSI = MSDV_z / 3 %, MSDV_z = sqrt(integral of Wf-weighted a_z^2 dt).
double iso_msi(const HeadMotion& m) {
  std::vector<double> dt, az;
  const double step = m.t[1] - m.t[0];  // uniform: one matrix exponential for the whole series
  for (std::size_t k = 1; k < m.size(); ++k) dt.push_back(step), az.push_back(m.specific_force[k].z() - core::kGravity);
  const std::vector<double> weighted = simulate_zoh(iso2631_wf(), dt, az);
  double dose = 0.0;
  for (std::size_t k = 0; k < weighted.size(); ++k) dose += weighted[k] * weighted[k] * dt[k];
  return std::sqrt(dose) / 3.0;
}

struct Published {
  double rms_g, hz, sick;        // O'Hanlon & McCauley 1974 / McCauley et al. 1976: % sick after 2 h
  double model_low, model_high;  // where IN1 lands (its known deviations, measured)
};

}  // namespace

// The 2 h vertical-oscillation data. IN1 fits 0.2 Hz (71 +- 3 %, as required);
// at 0.18 and 0.25 Hz it under-predicts by ~2 %-points, at 0.5 Hz it is within
// 2 (its over-prediction shows at higher frequencies than these), and at the
// weakest, slowest case (0.111 g, 0.167 Hz) it over-predicts by ~7.
// ISO 2631-1's MSDV_z / 3 agrees within 12 %-points on every case.
TEST(Sickness, VerticalOscillationMatchesPublishedIncidence) {
  for (const Published c : {Published{0.234, 0.2, 71, 68, 74},
                            {0.17, 0.18, 60, 55, 60},
                            {0.333, 0.25, 69, 64, 69},
                            {0.222, 0.5, 14, 13, 17},
                            {0.555, 0.5, 42, 40, 45},
                            {0.111, 0.167, 30, 35, 38}}) {
    const HeadMotion m = oscillation(Eigen::Vector3d::UnitZ(), c.rms_g, c.hz, 7200.0, 0.01);
    const double msi = msi_after(m);
    EXPECT_GE(msi, c.model_low) << c.rms_g << " g at " << c.hz << " Hz (published " << c.sick << " %)";
    EXPECT_LE(msi, c.model_high) << c.rms_g << " g at " << c.hz << " Hz (published " << c.sick << " %)";
    EXPECT_NEAR(iso_msi(m), msi, 12.5) << c.rms_g << " g at " << c.hz << " Hz";
  }
}

// The 2 h result does not depend on the step: 0.01 s against 0.001 s, on the
// samples and on the integrator's sub-steps.
TEST(Sickness, TwoHoursAgreeBetweenStepSizes) {
  const double coarse = msi_after(oscillation(Eigen::Vector3d::UnitZ(), 0.234, 0.2, 7200.0, 0.01));
  const double fine =
      msi_after(oscillation(Eigen::Vector3d::UnitZ(), 0.234, 0.2, 7200.0, 0.001), SicknessModel::in1, 0.001);
  EXPECT_LT(std::abs(coarse - fine), 0.05);  // %-points; required < 0.5
}

// Without rotation the model is linear and the same on every axis.
TEST(Sickness, TranslationIsIsotropic) {
  const double z = msi_after(oscillation(Eigen::Vector3d::UnitZ(), 0.2, 0.2, 900.0, 0.01));
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 1, 1).normalized()})
    EXPECT_NEAR(msi_after(oscillation(axis, 0.2, 0.2, 900.0, 0.01)), z, 1e-9 * z) << axis.transpose();
  EXPECT_GT(z, 1.0);
}

// Roll 10 deg at 0.2 Hz, seen by a head at the roll axis: rotation and the
// tilting gravity only. Non-zero, and the same at 0.01 s and 0.001 s.
TEST(Sickness, RotationAloneIsSickeningAndStepIndependent) {
  auto roll = [](double dt) {
    HeadMotion m;
    const double amplitude = 10.0 * core::kDegree, w = core::kTwoPi * 0.2;
    for (int k = 0; k * dt <= 1200.0 + 1e-9; ++k) {
      const double t = k * dt, phi = amplitude * std::sin(w * t);
      m.add(t, core::kGravity * Eigen::Vector3d(0.0, std::sin(phi), std::cos(phi)),
            Eigen::Vector3d(amplitude * w * std::cos(w * t), 0, 0));
    }
    return m;
  };
  const double coarse = msi_after(roll(0.01)), fine = msi_after(roll(0.001), SicknessModel::in1, 0.001);
  EXPECT_GT(coarse, 0.5);
  EXPECT_NEAR(coarse, fine, 0.01 * coarse);
}

// At rest (upright or tilted) the states start converged: nothing accumulates.
TEST(Sickness, AtRestNothingAccumulates) {
  for (const Eigen::Vector3d& f : {Eigen::Vector3d(0, 0, core::kGravity), Eigen::Vector3d(1.0, -0.5, 9.7)}) {
    HeadMotion m;
    for (int k = 0; k <= 60000; ++k) m.add(0.01 * k, f, Eigen::Vector3d::Zero());
    for (SicknessModel model : {SicknessModel::in1, SicknessModel::wada2018}) {
      const SicknessTrace tr = predict_sickness(m, SicknessParams::of(model));
      EXPECT_LT(tr.msi.back(), 1e-12);
      EXPECT_LT(tr.conflict.back(), 1e-9);
      EXPECT_NEAR((tr.sensed_vertical.back() - f).norm(), 0.0, 1e-9);
    }
  }
}

TEST(Sickness, ModelsDifferAndParse) {
  const SicknessParams in1 = SicknessParams::of(SicknessModel::in1), w18 = SicknessParams::of(SicknessModel::wada2018);
  EXPECT_EQ(in1.k_w, 0.1);
  EXPECT_EQ(w18.k_w, 0.8);
  EXPECT_EQ(w18.tau, 5.0);
  EXPECT_EQ(parse_sickness_model("wada2018", "test"), SicknessModel::wada2018);
  EXPECT_STREQ(to_string(SicknessModel::in1), "in1");
  // The 2018 set is much less sensitive to pure vertical motion (with the same b, tau_I, P).
  const HeadMotion m = oscillation(Eigen::Vector3d::UnitZ(), 0.234, 0.2, 1800.0, 0.01);
  EXPECT_LT(msi_after(m, SicknessModel::wada2018), 0.5 * msi_after(m));
}

// The head's motion against rigid-body kinematics: a steady turn gives the
// centripetal term at the seat, a static roll tilts gravity into the head frame.
TEST(Sickness, HeadMotionFollowsRigidBodyKinematics) {
  const Eigen::Vector3d seat(-0.2, -0.37, 0.65);
  VehicleMotion turn;
  const double r = 0.3, v = 10.0;  // rad/s, m/s
  for (int k = 0; k <= 100; ++k) {
    turn.t.push_back(0.01 * k), turn.roll.push_back(0.0), turn.pitch.push_back(0.0);
    turn.yaw_rate.push_back(r), turn.acceleration.emplace_back(0.0, v * r, 0.0);  // centripetal at the centre of mass
  }
  const HeadMotion h = head_motion(turn, seat);
  const Eigen::Vector3d expected(-r * r * seat.x(), v * r - r * r * seat.y(), core::kGravity);
  for (std::size_t k = 0; k < h.size(); ++k) {
    EXPECT_NEAR((h.specific_force[k] - expected).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR((h.angular_velocity[k] - Eigen::Vector3d(0, 0, r)).norm(), 0.0, 1e-12);
  }
  VehicleMotion tilt = turn;
  const double phi = 0.1;
  for (std::size_t k = 0; k < tilt.t.size(); ++k)
    tilt.roll[k] = phi, tilt.yaw_rate[k] = 0.0, tilt.acceleration[k].setZero();
  const HeadMotion ht = head_motion(tilt, seat);
  EXPECT_NEAR((ht.specific_force[50] - core::kGravity * Eigen::Vector3d(0, std::sin(phi), std::cos(phi))).norm(), 0.0,
              1e-12);
  EXPECT_NEAR(ht.angular_velocity[50].norm(), 0.0, 1e-12);
}

// Laps run back to back without a seam: 30 laps of a 69.01 s oscillation that
// happens to fit whole periods equal one long oscillation, and the summary reads
// the minutes reached; recording every 0.1 s keeps the end.
TEST(Sickness, RepeatedLapsAreContinuousAndSummaryReadsTheMinutes) {
  const HeadMotion lap =
      oscillation(Eigen::Vector3d::UnitZ(), 0.2, 0.2, 70.0 - 0.01, 0.01);  // 14 whole periods with the seam
  const HeadMotion whole = oscillation(Eigen::Vector3d::UnitZ(), 0.2, 0.2, 30 * 70.0 - 0.01, 0.01);
  SicknessIntegration laps;
  laps.laps = 30;
  const SicknessTrace tr = predict_sickness(lap, SicknessParams::of(SicknessModel::in1), laps);
  const SicknessTrace ref = predict_sickness(whole, SicknessParams::of(SicknessModel::in1));
  ASSERT_EQ(tr.t.size(), ref.t.size());
  EXPECT_NEAR(tr.t.back(), ref.t.back(), 1e-6);
  EXPECT_NEAR(tr.msi.back(), ref.msi.back(), 1e-6 * ref.msi.back());
  const SicknessSummary s = summarise(tr);
  ASSERT_EQ(s.msi_at_min.size(), 2u);  // 10 and 30 min reached in 35 min, not 60
  EXPECT_EQ(s.msi_at_min[1].first, 30);
  EXPECT_GT(s.msi_at_min[1].second, s.msi_at_min[0].second);
  EXPECT_NEAR(s.duration, 30 * 70.0 - 0.01, 1e-6);
  EXPECT_EQ(s.msi_final, tr.msi.back());
  EXPECT_GE(s.msi_peak, s.msi_final);
  laps.record_period = 0.1;
  const SicknessTrace sparse = predict_sickness(lap, SicknessParams::of(SicknessModel::in1), laps);
  EXPECT_NEAR(static_cast<double>(sparse.t.size()), 21000.0, 2.0);
  EXPECT_EQ(sparse.t.back(), tr.t.back());
  EXPECT_EQ(sparse.msi.back(), tr.msi.back());
}
