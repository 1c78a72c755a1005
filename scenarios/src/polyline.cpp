#include "calmride/scenarios/polyline.hpp"

#include "calmride/core/interpolate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace calmride::scenarios {

Polyline centre_line(const scenarios::Route& route) {
  std::vector<Eigen::Vector2d> points;
  for (const scenarios::Station& st : route.stations()) points.push_back(st.centre.position());
  return Polyline(points);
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

Polyline::Polyline(std::vector<Eigen::Vector2d> points, std::vector<double> headings, std::vector<double> curvatures)
    : Polyline(std::move(points)) {
  if (headings.size() != points_.size() || curvatures.size() != points_.size())
    throw std::invalid_argument("Polyline: one heading and one curvature per point");
  headings_ = std::move(headings);
  curvatures_ = std::move(curvatures);
}

double Polyline::heading_in(std::size_t i, double u) const {
  if (!headings_.empty()) return core::lerp_angle(headings_[i], headings_[i + 1], u);
  const Eigen::Vector2d d = points_[i + 1] - points_[i];
  return std::atan2(d.y(), d.x());
}

PathErrors Polyline::errors(const Eigen::Vector2d& position, double heading) const {
  return errors_near(position, heading, 0, 0, points_.size());
}

PathErrors Polyline::errors_near(const Eigen::Vector2d& position, double heading, std::size_t hint, std::size_t back,
                                 std::size_t ahead) const {
  PathErrors best;
  double best_distance = std::numeric_limits<double>::infinity(), best_u = 0.0;
  const std::size_t first = hint > back ? hint - back : 0, last = std::min(points_.size() - 1, hint + ahead + 1);
  for (std::size_t i = first; i < last; ++i) {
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
      best.segment = i;
      best_u = u;
    }
  }
  best.heading = core::wrap_angle(heading - heading_in(best.segment, best_u));
  return best;
}

PathErrors Polyline::errors_ahead(const Eigen::Vector2d& position, double heading, double from, double reach) const {
  const std::size_t hint = segment_at(from);
  return errors_near(position, heading, hint, 2, segment_at(from + reach + 5.0) - hint + 1);
}

std::size_t Polyline::segment_at(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const std::size_t i = it == cumulative_.begin() ? 0 : static_cast<std::size_t>(it - cumulative_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Eigen::Vector2d Polyline::point_at(double s) const {
  s = std::clamp(s, 0.0, length());
  const std::size_t i = segment_at(s);
  const double u = (s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]);
  return points_[i] + u * (points_[i + 1] - points_[i]);
}

double Polyline::heading_at(double s) const {
  s = std::clamp(s, 0.0, length());
  const std::size_t i = segment_at(s);
  return heading_in(i, (s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]));
}

double Polyline::curvature_at(double s) const {
  if (curvatures_.empty()) return 0.0;
  s = std::clamp(s, 0.0, length());
  const std::size_t i = segment_at(s);
  return core::lerp(curvatures_[i], curvatures_[i + 1], (s - cumulative_[i]) / (cumulative_[i + 1] - cumulative_[i]));
}

}  // namespace calmride::scenarios
