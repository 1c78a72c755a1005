#include "calmride/scenarios/surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::scenarios {

RoadSurface::RoadSurface(const Route& route, double spacing) : knots_(route.scenario().surface) {
  const std::size_t n = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(route.length() / spacing)));
  for (std::size_t i = 0; i <= n; ++i) {
    const double s = route.length() * static_cast<double>(i) / static_cast<double>(n);
    points_.push_back(route.at(s).position());
    stations_.push_back(s);
  }
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) tangents_.push_back((points_[i + 1] - points_[i]).normalized());
}

RoadSurface::Contact RoadSurface::at(double x, double y, std::size_t& hint) const {
  Contact c;
  if (flat()) return c;
  const Eigen::Vector2d q(x, y);
  const std::size_t last = tangents_.size() - 1;
  auto along = [&](std::size_t i) { return (q - points_[i]).dot(tangents_[i]); };
  if (hint > last || (q - points_[hint]).squaredNorm() > 100.0) {  // lost (or first query): search all
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i <= last; ++i)
      if (const double d = (q - points_[i]).squaredNorm(); d < best) best = d, hint = i;
  }
  std::size_t i = std::min(hint, last);
  for (int steps = 0; steps < 1000; ++steps) {  // walk to the segment whose span holds the projection
    const double u = along(i);
    if (u < 0.0 && i > 0)
      --i;
    else if (u > stations_[i + 1] - stations_[i] && i < last)
      ++i;
    else
      break;
  }
  hint = i;
  const Eigen::Vector2d t = tangents_[i], left(-t.y(), t.x());
  const double u = std::clamp(along(i), 0.0, stations_[i + 1] - stations_[i]);
  c.s = stations_[i] + u;
  c.offset = (q - points_[i]).dot(left);
  const Route::SurfacePoint p = surface_at(knots_, c.s, c.offset);
  c.z = p.z;
  const Eigen::Vector2d gradient = p.dz_ds * t + p.dz_doffset * left;
  c.normal = Eigen::Vector3d(-gradient.x(), -gradient.y(), 1.0).normalized();
  return c;
}

}  // namespace calmride::scenarios
