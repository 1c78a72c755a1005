#include "calmride/planner/kinematics.hpp"

#include "internal/segment.hpp"

#include <cmath>
#include <stdexcept>

namespace calmride::planner {

Kinematics compute_kinematics(const std::vector<Eigen::Vector2d>& points, const std::vector<double>& speeds,
                              const Eigen::Vector2d& previous) {
  const std::size_t n = points.size();
  if (n < 2 || speeds.size() != n) throw std::invalid_argument("compute_kinematics: need N >= 2 points and N speeds");
  Kinematics k;
  k.time.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Vector2d& before = i == 0 ? previous : points[i - 1];
    const auto s = internal::segment_kinematics(before.data(), points[i].data(), points[i + 1].data(), speeds[i], speeds[i + 1]);
    k.length.push_back(s.length);
    k.heading.push_back(std::atan2(points[i + 1].y() - points[i].y(), points[i + 1].x() - points[i].x()));
    k.heading_change.push_back(s.heading_change);
    k.curvature.push_back(s.curvature);
    k.ax.push_back(s.ax);
    k.ay.push_back(s.ay);
    k.dt.push_back(s.dt);
    k.time[i + 1] = k.time[i] + s.dt;
  }
  k.travel_time = k.time.back();
  return k;
}

}  // namespace calmride::planner
