#include "calmride/tracking/path_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace calmride::tracking {

double wrap_angle(double angle) {
  constexpr double kPi = 3.14159265358979323846;
  angle = std::fmod(angle + kPi, 2.0 * kPi);
  if (angle <= 0.0) angle += 2.0 * kPi;
  return angle - kPi;
}

Polyline::Polyline(std::vector<Eigen::Vector2d> points) : points_(std::move(points)) {
  if (points_.size() < 2) throw std::invalid_argument("Polyline needs at least two points");
  cumulative_.assign(points_.size(), 0.0);
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const double d = (points_[i] - points_[i - 1]).norm();
    if (d <= 0.0) throw std::invalid_argument("Polyline has repeated point " + std::to_string(i));
    cumulative_[i] = cumulative_[i - 1] + d;
  }
}

PathErrors Polyline::errors(const Eigen::Vector2d& position, double heading) const {
  PathErrors best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const Eigen::Vector2d a = points_[i];
    const Eigen::Vector2d ab = points_[i + 1] - a;
    const double length = cumulative_[i + 1] - cumulative_[i];
    const double u = std::clamp((position - a).dot(ab) / (length * length), 0.0, 1.0);
    const Eigen::Vector2d nearest = a + u * ab;
    const double distance = (position - nearest).norm();
    if (distance < best_distance) {
      best_distance = distance;
      const Eigen::Vector2d t = ab / length;
      const Eigen::Vector2d r = position - nearest;
      best.along = cumulative_[i] + u * length;
      best.lateral = t.x() * r.y() - t.y() * r.x();
      best.heading = wrap_angle(heading - std::atan2(t.y(), t.x()));
      best.segment = i;
    }
  }
  return best;
}

}  // namespace calmride::tracking
