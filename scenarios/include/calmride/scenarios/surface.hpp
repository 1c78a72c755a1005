#pragma once
// The road surface in world coordinates, for the vehicle's wheel rays: height
// and unit normal at (x, y), from the route's centre line (projected with a
// hint, so a query near the last one costs a few dot products) and its
// surface knots. A value object: it keeps no reference to the Route.
#include "calmride/scenarios/route.hpp"

#include <Eigen/Core>

#include <vector>

namespace calmride::scenarios {

// Height (m) and slopes of the surface at station s, lateral offset (m, + left).
Route::SurfacePoint surface_at(const std::vector<SurfaceKnot>& knots, double s, double offset);

class RoadSurface {
 public:
  explicit RoadSurface(const Route& route, double spacing = 0.5);  // m between centre-line samples
  bool flat() const { return knots_.empty(); }

  struct Contact {
    double z = 0.0;                                     // m
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, world frame
    double s = 0.0, offset = 0.0;                       // m, where (x, y) projects on the centre line
  };
  // `hint`: a centre-line segment index near (x, y), updated for the next query.
  Contact at(double x, double y, std::size_t& hint) const;

 private:
  std::vector<SurfaceKnot> knots_;
  std::vector<Eigen::Vector2d> points_, tangents_;  // samples and unit tangents of the segments to the next
  std::vector<double> stations_;                    // m, s at each sample
};

}  // namespace calmride::scenarios
