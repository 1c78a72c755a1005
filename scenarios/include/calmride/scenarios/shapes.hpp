#pragma once
// Plane shapes of the world checks (docs/VALIDATION.md): polygons (rectangles as their
// four corners; simple, convex or not) and circles, with the distance, containment
// and constant-velocity time-to-contact between them.
#include <Eigen/Core>

#include <optional>
#include <vector>

namespace calmride::scenarios {

// A polygon (radius 0, three vertices at least, in order) or a circle (one vertex, its
// centre, and a radius > 0). Coordinates in whatever frame holds it (an obstacle's: its
// state's position and orientation; a goal's or a footprint's: the world's), m.
struct Shape {
  std::vector<Eigen::Vector2d> vertices;
  double radius = 0.0;
  bool circle() const { return radius > 0.0; }
};

// A length x width rectangle centred at `centre`, its length along `orientation` (rad).
Shape rectangle(double length, double width, const Eigen::Vector2d& centre = Eigen::Vector2d::Zero(),
                double orientation = 0.0);
Shape circle(double radius, const Eigen::Vector2d& centre = Eigen::Vector2d::Zero());
// The shape turned by `heading` about the origin, then moved to (x, y): from a body's frame to the world's.
Shape placed(const Shape& local, double x, double y, double heading);

// Centre and radius of a circle around the shape (the broad phase of the checks).
struct Bounds {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;
};
Bounds bounds(const Shape& s);
// How far (m) the shapes reach from their frame's origin: the radius of a circle about it holding them all.
double reach(const std::vector<Shape>& shapes);
// The outline as points: a polygon's vertices, a circle's as a 32-gon (drawing).
std::vector<Eigen::Vector2d> outline_points(const Shape& s);

// Inside, or within `tolerance` (m) of its outline.
bool contains(const Shape& s, const Eigen::Vector2d& point, double tolerance = 0.0);
// 0 inside the shape, else the distance of `point` to it (m).
double distance(const Shape& s, const Eigen::Vector2d& point);
// 0 when the shapes overlap or touch, else the smallest distance between them (m).
double distance(const Shape& a, const Shape& b);
// The first time tau in [0, horizon] (s) at which `b`, moving at the constant velocity
// `velocity` relative to `a` (m/s), touches `a`; 0 when they touch now; nullopt when
// they do not meet within the horizon. A circle counts as its circumscribed 16-gon.
std::optional<double> time_to_contact(const Shape& a, const Shape& b, const Eigen::Vector2d& velocity, double horizon);

}  // namespace calmride::scenarios
