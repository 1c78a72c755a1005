// Waypoint kinematics against analytic cases.
#include "calmride/planner/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace calmride::planner;

TEST(Kinematics, StraightRoadAtConstantSpeedHasNoAcceleration) {
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k <= 50; ++k) p.emplace_back(2.0 * k, 0.0);
  const std::vector<double> v(p.size(), 15.0);
  const Kinematics kin = compute_kinematics(p, v, Eigen::Vector2d(-2.0, 0.0));
  for (std::size_t k = 0; k < kin.dt.size(); ++k) {
    EXPECT_NEAR(kin.ax[k], 0.0, 1e-15);
    EXPECT_NEAR(kin.ay[k], 0.0, 1e-15);
    EXPECT_NEAR(kin.dt[k], 2.0 / 15.0, 1e-15);
  }
  EXPECT_NEAR(kin.travel_time, 100.0 / 15.0, 1e-12);
}

TEST(Kinematics, ArcAtConstantSpeedGivesVSquaredOverR) {
  const double r = 40.0, step = 2.0 / r, v = 12.0;  // 2 m of arc between stations
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k <= 60; ++k) p.emplace_back(r * std::sin(k * step), r - r * std::cos(k * step));  // left turn
  const Eigen::Vector2d before(r * std::sin(-step), r - r * std::cos(-step));
  const Kinematics kin = compute_kinematics(p, std::vector<double>(p.size(), v), before);
  for (std::size_t k = 0; k < kin.dt.size(); ++k) {
    EXPECT_NEAR(kin.heading_change[k], step, 1e-12);      // chords of a circle turn by the subtended angle
    EXPECT_NEAR(kin.ay[k], v * v / r, 1e-3 * v * v / r);  // chord vs arc length: relative error step^2/24
    EXPECT_NEAR(kin.curvature[k], 1.0 / r, 1e-3 / r);
  }
}

TEST(Kinematics, RightTurnIsNegative) {
  const std::vector<Eigen::Vector2d> p = {{0.0, 0.0}, {1.0, -1.0}};
  const Kinematics kin = compute_kinematics(p, {10.0, 10.0}, Eigen::Vector2d(-1.0, 0.0));
  EXPECT_NEAR(kin.heading_change[0], -3.14159265358979 / 4.0, 1e-12);
  EXPECT_LT(kin.ay[0], 0.0);
}

TEST(Kinematics, ConstantAccelerationIsRecovered) {
  // v^2 = v0^2 + 2 a s on a straight line.
  const double a = 1.5, v0 = 5.0;
  std::vector<Eigen::Vector2d> p;
  std::vector<double> v;
  for (int k = 0; k <= 30; ++k) {
    p.emplace_back(3.0 * k, 0.0);
    v.push_back(std::sqrt(v0 * v0 + 2.0 * a * 3.0 * k));
  }
  const Kinematics kin = compute_kinematics(p, v, Eigen::Vector2d(-3.0, 0.0));
  double t = 0.0;
  for (std::size_t k = 0; k < kin.dt.size(); ++k) {
    EXPECT_NEAR(kin.ax[k], a, 1e-12);
    t += kin.dt[k];
  }
  EXPECT_NEAR(t, (v.back() - v0) / a, 1e-10);  // exact under constant acceleration
}

// Continuous model on a circle with uneven spacing: the Menger curvature of any
// three points on a circle is exactly 1/R, so a_y = v_k^2 / R at every station
// (the paper's dpsi/d would vary with the spacing), and the station heading is
// the circle's tangent.
TEST(Kinematics, ContinuousModelOnACircleGivesExactCurvature) {
  const double r = 30.0;
  std::vector<Eigen::Vector2d> p;
  std::vector<double> angle, v;
  for (int k = 0; k <= 40; ++k) {
    angle.push_back(0.05 * k + 0.01 * (k % 3));  // uneven
    p.emplace_back(r * std::sin(angle.back()), r - r * std::cos(angle.back()));
    v.push_back(8.0 + 0.1 * k);
  }
  const Eigen::Vector2d before(r * std::sin(-0.05), r - r * std::cos(-0.05));
  const Kinematics kin = compute_kinematics(p, v, before, KinematicsModel::continuous);
  for (std::size_t k = 0; k < kin.dt.size(); ++k) {
    EXPECT_NEAR(kin.curvature[k], 1.0 / r, 1e-12) << k;
    EXPECT_NEAR(kin.ay[k], v[k] * v[k] / r, 1e-10) << k;
  }
  // The heading assumes curvature linear between stations: on a circle exact but for (kappa d)^3 / 48.
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_NEAR(kin.station_heading[k], angle[k], 1e-5) << k;
  EXPECT_NEAR(kin.station_curvature.back(), 1.0 / r, 1e-12);
  // The paper's model on the same waypoints: a per-segment curvature that follows the spacing.
  const Kinematics paper = compute_kinematics(p, v, before);
  EXPECT_GT(std::abs(paper.curvature[2] - 1.0 / r), 1e-3 / r);
}
