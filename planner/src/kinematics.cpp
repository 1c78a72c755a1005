#include "calmride/planner/kinematics.hpp"

#include "calmride/core/constants.hpp"
#include "internal/segment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace calmride::planner {

const char* to_string(KinematicsModel model) { return core::enum_name(kinematics_model_names, model); }

namespace {

double direction(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x());
}

// The continuous model's heading at station i, consistent with a curvature
// that varies linearly between the stations' (a clothoid through each segment):
// such a segment's chord turns from the heading at its start by d (2 kappa_0 + kappa_1) / 6
// and falls short of the one at its end by d (kappa_0 + 2 kappa_1) / 6. The mean of
// the estimates from both chords inside, the one chord at the last station. At
// the first, the tangent of the circle through the point before, it and the next
// (whose curvature it holds): the heading of the car the path starts from.
double station_heading(const std::vector<Eigen::Vector2d>& p, std::size_t i, const Kinematics& k) {
  const std::size_t n = p.size();
  if (i == 0) return direction(p[0], p[1]) - std::asin(std::clamp(0.5 * k.curvature[0] * k.length[0], -1.0, 1.0));
  const auto kappa = [&](std::size_t j) {
    return k.curvature[std::min(j, n - 2)];
  };  // the last station holds the one before
  double sum = 0.0;
  int count = 0;
  if (i + 1 < n) sum += direction(p[i], p[i + 1]) - k.length[i] * (2.0 * kappa(i) + kappa(i + 1)) / 6.0, ++count;
  if (i > 0) {
    double from_before = direction(p[i - 1], p[i]) + k.length[i - 1] * (kappa(i - 1) + 2.0 * kappa(i)) / 6.0;
    if (count) from_before = sum + std::remainder(from_before - sum, core::kTwoPi);  // on the same branch
    sum += from_before, ++count;
  }
  return sum / count;
}

}  // namespace

Kinematics compute_kinematics(const std::vector<Eigen::Vector2d>& points, const std::vector<double>& speeds,
                              const Eigen::Vector2d& previous, KinematicsModel model) {
  const std::size_t n = points.size();
  if (n < 2 || speeds.size() != n) throw std::invalid_argument("compute_kinematics: need N >= 2 points and N speeds");
  Kinematics k;
  k.time.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Vector2d& before = i == 0 ? previous : points[i - 1];
    const auto s = internal::segment_kinematics_in(model, before.data(), points[i].data(), points[i + 1].data(),
                                                   speeds[i], speeds[i + 1]);
    k.length.push_back(s.length);
    k.heading.push_back(direction(points[i], points[i + 1]));
    k.heading_change.push_back(s.heading_change);
    k.curvature.push_back(s.curvature);
    k.ax.push_back(s.ax);
    k.ay.push_back(s.ay);
    k.dt.push_back(s.dt);
    k.time[i + 1] = k.time[i] + s.dt;
  }
  k.travel_time = k.time.back();
  for (std::size_t i = 0; i < n; ++i) {
    const bool continuous = model == KinematicsModel::continuous;
    k.station_heading.push_back(continuous ? station_heading(points, i, k) : k.heading[std::min(i, n - 2)]);
    k.station_curvature.push_back(k.curvature[std::min(i, n - 2)]);
  }
  return k;
}

}  // namespace calmride::planner
