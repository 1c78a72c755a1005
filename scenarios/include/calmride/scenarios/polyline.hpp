#pragma once
// Tracking errors of a pose relative to a reference polyline: the nearest point,
// the signed lateral error (positive = pose left of the path) and heading error.
#include "calmride/scenarios/route.hpp"

#include <Eigen/Core>

#include <vector>

namespace calmride::scenarios {

struct PathErrors {
  double along = 0.0;       // m, arc length of the nearest point on the path
  double lateral = 0.0;     // m, positive when the pose is left of the path
  double heading = 0.0;     // rad, pose heading minus path heading, wrapped to (-pi, pi]
  std::size_t segment = 0;  // index of the polyline segment holding the nearest point
};

class Polyline {
 public:
  explicit Polyline(std::vector<Eigen::Vector2d> points);  // at least 2 distinct points
  // A smooth path sampled densely: its heading (rad) and curvature (1/m, + left)
  // at each point, interpolated linearly along the segments (heading errors and
  // curvatures are then continuous along the path).
  Polyline(std::vector<Eigen::Vector2d> points, std::vector<double> headings, std::vector<double> curvatures);
  PathErrors errors(const Eigen::Vector2d& position, double heading) const;
  // Searches only segments [hint - back, hint + ahead] (for tracking along the path).
  PathErrors errors_near(const Eigen::Vector2d& position, double heading, std::size_t hint, std::size_t back,
                         std::size_t ahead) const;
  // Following a point along the path: searches from two segments behind arc length
  // `from` to `reach` + 5 m beyond it (reach: how far the point may have moved).
  PathErrors errors_ahead(const Eigen::Vector2d& position, double heading, double from, double reach) const;
  // Point, direction and curvature at arc length s (clamped to the path). Without
  // sampled headings the direction is the segment's and the curvature is 0.
  Eigen::Vector2d point_at(double s) const;
  double heading_at(double s) const;
  double curvature_at(double s) const;
  double length() const { return cumulative_.back(); }
  const std::vector<Eigen::Vector2d>& points() const { return points_; }
  const std::vector<double>& arc_lengths() const { return cumulative_; }  // m, at each point

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> cumulative_;             // arc length at each point
  std::vector<double> headings_, curvatures_;  // empty, or one per point
  std::size_t segment_at(double s) const;
  double heading_in(std::size_t segment, double u) const;  // at fraction u of a segment
};

// The route's lane centre through its stations, for projecting positions onto it.
Polyline centre_line(const scenarios::Route& route);

}  // namespace calmride::scenarios
