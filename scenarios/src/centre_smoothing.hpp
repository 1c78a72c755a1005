#pragma once
// The smoothest centre line within a band about a polyline of centre points: the
// points resampled every `spacing` along it, each moved along its segment's normal
// by at most `band` so that the sum of squared second differences (h^2 times the
// curvature) is least; the ends stay put. A box-constrained least-squares problem,
// solved by an active set over a banded (sparse LDLT) system.
#include "calmride/core/method_status.hpp"
#include "points_lane.hpp"

#include <vector>

namespace calmride::scenarios::internal {

struct Smoothing {
  double spacing = 1.0;  // m between the resampled points
  double band = 0.035;   // m each may move off the polyline
};

// The resampled, moved points with their headings (the circle through each and its
// neighbours); each carries its segment's width, limit and label. `status`: converged
// when the active set repeated; iteration_limit when its round limit stopped it (the
// points are then the last round's, clamped into the band).
struct Smoothed {
  std::vector<CentreVertex> points;
  core::MethodStatus status = core::MethodStatus::converged;
  int rounds = 0;  // active-set rounds taken
};
// `points` needs two distinct points at least.
Smoothed smoothest_within(const std::vector<CentreVertex>& points, const Smoothing& smoothing);

}  // namespace calmride::scenarios::internal
