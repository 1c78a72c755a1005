#include "reference.hpp"

#include "calmride/core/cubic_spline.hpp"
#include "calmride/core/interpolate.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace calmride::tracking::internal {
namespace {

// The spline through the waypoints, sampled every <= max_spacing with its
// heading and curvature; `waypoint_sample[k]` is waypoint k's sample.
scenarios::Polyline spline_path(const planner::Plan& plan, double max_spacing,
                                std::vector<std::size_t>& waypoint_sample) {
  const std::size_t n = plan.rows.size();
  if (n < 2) throw std::invalid_argument("Reference: a plan needs at least two waypoints");
  std::vector<double> sigma{0.0}, xs, ys;
  for (const planner::PlanRow& r : plan.rows) xs.push_back(r.x), ys.push_back(r.y);
  for (std::size_t k = 1; k < n; ++k) sigma.push_back(sigma.back() + std::hypot(xs[k] - xs[k - 1], ys[k] - ys[k - 1]));
  // End slopes (unit: sigma is nearly arc length): the first and last segments'
  // directions; the car starts along the first, the end conditions put the last along the lane.
  const double h0 = plan.rows.front().heading, hn = plan.rows[n - 2].heading;
  const core::CubicSpline x(sigma, xs, std::cos(h0), std::cos(hn)), y(sigma, ys, std::sin(h0), std::sin(hn));

  std::vector<Eigen::Vector2d> points;
  std::vector<double> headings, curvatures;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double h = sigma[k + 1] - sigma[k];
    const int pieces = std::max(1, static_cast<int>(std::ceil(h / max_spacing - 1e-9)));
    waypoint_sample.push_back(points.size());
    for (int j = 0; j < pieces + (k + 2 == n ? 1 : 0); ++j) {
      double px, dx, ddx, py, dy, ddy;
      x.at(k, h * j / pieces, px, dx, ddx);
      y.at(k, h * j / pieces, py, dy, ddy);
      points.emplace_back(px, py);
      headings.push_back(std::atan2(dy, dx));
      curvatures.push_back((dx * ddy - dy * ddx) / std::pow(dx * dx + dy * dy, 1.5));
    }
  }
  waypoint_sample.push_back(points.size() - 1);
  return scenarios::Polyline(points, headings, curvatures);
}

// The planner's own path of a continuous plan: between waypoints k and k+1 the
// quintic p(u), u in [0, 1], with p = p_k, p' = d t_k, p'' = d^2 kappa_k n_k at
// u = 0 and the same at k+1 (d the chord length, t and n the unit tangent and
// left normal of the row's heading): it passes through every waypoint with the
// row's heading and curvature, so heading and curvature are continuous (G2).
scenarios::Polyline g2_path(const planner::Plan& plan, double max_spacing, std::vector<std::size_t>& waypoint_sample) {
  const std::size_t n = plan.rows.size();
  if (n < 2) throw std::invalid_argument("Reference: a plan needs at least two waypoints");
  std::vector<Eigen::Vector2d> points;
  std::vector<double> headings, curvatures;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const planner::PlanRow &a = plan.rows[k], &b = plan.rows[k + 1];
    const Eigen::Vector2d p0(a.x, a.y), p1(b.x, b.y);
    const double d = (p1 - p0).norm();
    const Eigen::Vector2d t0(std::cos(a.heading), std::sin(a.heading)), t1(std::cos(b.heading), std::sin(b.heading));
    const Eigen::Vector2d v0 = d * t0, v1 = d * t1;
    const Eigen::Vector2d a0 = d * d * a.curvature * Eigen::Vector2d(-t0.y(), t0.x()),
                          a1 = d * d * b.curvature * Eigen::Vector2d(-t1.y(), t1.x());
    // p(u) = c0 + c1 u + ... + c5 u^5 from the six end conditions.
    const Eigen::Vector2d delta = p1 - p0 - v0 - 0.5 * a0, dv = v1 - v0 - a0, da = a1 - a0;
    const Eigen::Vector2d c[6] = {p0,
                                  v0,
                                  0.5 * a0,
                                  10.0 * delta - 4.0 * dv + 0.5 * da,
                                  -15.0 * delta + 7.0 * dv - da,
                                  6.0 * delta - 3.0 * dv + 0.5 * da};
    const int pieces = std::max(1, static_cast<int>(std::ceil(d / max_spacing - 1e-9)));
    waypoint_sample.push_back(points.size());
    for (int j = 0; j < pieces + (k + 2 == n ? 1 : 0); ++j) {
      const double u = static_cast<double>(j) / pieces;
      Eigen::Vector2d p = c[5], dp = 5.0 * c[5], ddp = 20.0 * c[5];
      for (int i = 4; i >= 0; --i) p = p * u + c[i];
      for (int i = 4; i >= 1; --i) dp = dp * u + static_cast<double>(i) * c[i];
      for (int i = 4; i >= 2; --i) ddp = ddp * u + static_cast<double>(i * (i - 1)) * c[i];
      points.push_back(p);
      headings.push_back(std::atan2(dp.y(), dp.x()));
      curvatures.push_back((dp.x() * ddp.y() - dp.y() * ddp.x()) / std::pow(dp.squaredNorm(), 1.5));
    }
  }
  waypoint_sample.push_back(points.size() - 1);
  return scenarios::Polyline(points, headings, curvatures);
}

}  // namespace

Reference::Reference(const planner::Plan& plan, double max_spacing)
    : path_(plan.kinematics == planner::KinematicsModel::continuous
                ? g2_path(plan, max_spacing, waypoint_sample_)
                : spline_path(plan, max_spacing, waypoint_sample_)) {
  for (std::size_t k = 0; k < plan.rows.size(); ++k) {
    waypoint_s_.push_back(path_.arc_lengths()[waypoint_sample_[k]]);
    times_.push_back(plan.rows[k].t);
    speeds_.push_back(plan.rows[k].v);
  }
}

Reference::Sample Reference::at(double t) const {
  if (t >= duration()) return {length(), speeds_.back(), 0.0};
  t = std::max(t, 0.0);
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t k =
      std::min(static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - times_.begin() - 1, 0)), times_.size() - 2);
  // Cubic Hermite on [t_k, t_k+1]: s = S_k, S_k+1 and s' = v_k, v_k+1 at the ends.
  const double h = times_[k + 1] - times_[k], u = (t - times_[k]) / h;
  const double s0 = waypoint_s_[k], s1 = waypoint_s_[k + 1], m0 = speeds_[k] * h, m1 = speeds_[k + 1] * h;
  const double u2 = u * u, u3 = u2 * u;
  const double s = (2 * u3 - 3 * u2 + 1) * s0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * s1 + (u3 - u2) * m1;
  const double ds = (6 * u2 - 6 * u) * s0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * s1 + (3 * u2 - 2 * u) * m1;
  const double dds = (12 * u - 6) * s0 + (6 * u - 4) * m0 + (-12 * u + 6) * s1 + (6 * u - 2) * m1;
  return {s, ds / h, dds / (h * h)};
}

double Reference::planned_speed_at(double s) const {
  const core::Bracket b = core::bracket(waypoint_s_, s);
  return core::lerp(speeds_[b.lower], speeds_[b.upper], b.fraction);
}

double Reference::peak_lateral_acceleration(double* where) const {
  double peak = 0.0, at_s = 0.0;
  for (const double s : path_.arc_lengths()) {
    const double v = planned_speed_at(s), a = v * v * std::abs(path_.curvature_at(s));
    if (a > peak) peak = a, at_s = s;
  }
  if (where) *where = at_s;
  return peak;
}

}  // namespace calmride::tracking::internal
