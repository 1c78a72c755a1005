// Plane geometry of the world checks: exact for polygons and circles, except the
// time to contact, which takes a circle as its circumscribed 16-gon.
#include "calmride/scenarios/shapes.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::scenarios {
namespace {

constexpr int kCircleSides = 16;  // for the time to contact

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + u * ab - p).norm();
}

// Whether segments [a, b] and [c, d] share a point (touching included).
bool segments_meet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  const auto on = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r, double side) {
    return side == 0.0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

// Crossing-number test of a polygon's interior.
bool inside_polygon(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++)
    if ((v[i].y() > p.y()) != (v[j].y() > p.y()) &&
        p.x() < v[j].x() + (p.y() - v[j].y()) * (v[i].x() - v[j].x()) / (v[i].y() - v[j].y()))
      in = !in;
  return in;
}

// The distance of a point to a polygon's outline.
double outline_distance(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++)
    best = std::min(best, point_segment_distance(p, v[j], v[i]));
  return best;
}

double polygon_distance(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (inside_polygon(a, b.front()) || inside_polygon(b, a.front())) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = a.size() - 1; i < a.size(); j = i++)
    for (std::size_t k = 0, l = b.size() - 1; k < b.size(); l = k++) {
      if (segments_meet(a[j], a[i], b[l], b[k])) return 0.0;
      best = std::min({best, point_segment_distance(a[i], b[l], b[k]), point_segment_distance(b[k], a[j], a[i])});
    }
  return best;
}

std::vector<Eigen::Vector2d> as_polygon(const Shape& s) {
  if (!s.circle()) return s.vertices;
  std::vector<Eigen::Vector2d> v;
  const double r = s.radius / std::cos(M_PI / kCircleSides);
  for (int i = 0; i < kCircleSides; ++i) {
    const double a = 2.0 * M_PI * i / kCircleSides;
    v.push_back(s.vertices.front() + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return v;
}

// The first tau >= 0 at which p + tau v lies on segment [a, b] (infinity: never).
double ray_hits(const Eigen::Vector2d& p, const Eigen::Vector2d& v, const Eigen::Vector2d& a,
                const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double denominator = cross(v, e);
  if (denominator == 0.0) return std::numeric_limits<double>::infinity();  // parallel: the vertices' rays see it
  const double tau = cross(a - p, e) / denominator, u = cross(a - p, v) / denominator;
  return tau >= 0.0 && u >= 0.0 && u <= 1.0 ? tau : std::numeric_limits<double>::infinity();
}

// The first time a vertex of `moving` (velocity v) meets an edge of `fixed`.
double vertices_hit(const std::vector<Eigen::Vector2d>& moving, const Eigen::Vector2d& v,
                    const std::vector<Eigen::Vector2d>& fixed) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& p : moving)
    for (std::size_t i = 0, j = fixed.size() - 1; i < fixed.size(); j = i++)
      best = std::min(best, ray_hits(p, v, fixed[j], fixed[i]));
  return best;
}

}  // namespace

Shape rectangle(double length, double width, const Eigen::Vector2d& centre, double orientation) {
  const Eigen::Vector2d along(std::cos(orientation), std::sin(orientation)), side(-along.y(), along.x());
  const Eigen::Vector2d l = 0.5 * length * along, w = 0.5 * width * side;
  return Shape{{centre + l + w, centre - l + w, centre - l - w, centre + l - w}, 0.0};
}

Shape circle(double radius, const Eigen::Vector2d& centre) { return Shape{{centre}, radius}; }

Shape placed(const Shape& local, double x, double y, double heading) {
  const Eigen::Rotation2Dd turn(heading);
  Shape out{{}, local.radius};
  out.vertices.reserve(local.vertices.size());
  for (const Eigen::Vector2d& v : local.vertices) out.vertices.push_back(turn * v + Eigen::Vector2d(x, y));
  return out;
}

Bounds bounds(const Shape& s) {
  Eigen::Vector2d lo = s.vertices.front(), hi = lo;
  for (const Eigen::Vector2d& v : s.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  Bounds b{0.5 * (lo + hi), 0.0};
  for (const Eigen::Vector2d& v : s.vertices) b.radius = std::max(b.radius, (v - b.centre).norm());
  b.radius += s.radius;
  return b;
}

std::vector<Eigen::Vector2d> outline_points(const Shape& s) {
  if (!s.circle()) return s.vertices;
  std::vector<Eigen::Vector2d> v;
  for (int i = 0; i < 32; ++i)
    v.push_back(s.vertices.front() + s.radius * Eigen::Vector2d(std::cos(M_PI * i / 16), std::sin(M_PI * i / 16)));
  return v;
}

double reach(const std::vector<Shape>& shapes) {
  double r = 0.0;
  for (const Shape& s : shapes) {
    const Bounds b = bounds(s);
    r = std::max(r, b.centre.norm() + b.radius);
  }
  return r;
}

bool contains(const Shape& s, const Eigen::Vector2d& point, double tolerance) {
  if (s.circle()) return (point - s.vertices.front()).norm() <= s.radius + tolerance;
  return inside_polygon(s.vertices, point) || (tolerance > 0.0 && outline_distance(s.vertices, point) <= tolerance);
}

double distance(const Shape& s, const Eigen::Vector2d& point) {
  if (s.circle()) return std::max(0.0, (point - s.vertices.front()).norm() - s.radius);
  return inside_polygon(s.vertices, point) ? 0.0 : outline_distance(s.vertices, point);
}

double distance(const Shape& a, const Shape& b) {
  if (a.circle() && b.circle())
    return std::max(0.0, (a.vertices.front() - b.vertices.front()).norm() - a.radius - b.radius);
  if (a.circle() || b.circle()) {
    const Shape& round = a.circle() ? a : b;
    const Shape& polygon = a.circle() ? b : a;
    const Eigen::Vector2d& c = round.vertices.front();
    if (inside_polygon(polygon.vertices, c)) return 0.0;
    return std::max(0.0, outline_distance(polygon.vertices, c) - round.radius);
  }
  return polygon_distance(a.vertices, b.vertices);
}

std::optional<double> time_to_contact(const Shape& a, const Shape& b, const Eigen::Vector2d& velocity, double horizon) {
  if (distance(a, b) == 0.0) return 0.0;
  if (velocity.squaredNorm() == 0.0) return std::nullopt;
  const std::vector<Eigen::Vector2d> pa = as_polygon(a), pb = as_polygon(b);
  const double tau = std::min(vertices_hit(pb, velocity, pa), vertices_hit(pa, -velocity, pb));
  if (tau <= horizon) return tau;
  return std::nullopt;
}

}  // namespace calmride::scenarios
