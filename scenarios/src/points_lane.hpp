#pragma once
// The centre line through points, shared by lane CSVs and CommonRoad lanelets.
#include "calmride/scenarios/scenario.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace calmride::scenarios::internal {

// One point of a centre line and what holds from it to the next.
struct CentreVertex {
  Eigen::Vector2d at;
  double lane_width = 0.0;        // m, here
  std::optional<double> v_max;    // m/s, from here to the next point
  std::string label;              // where it comes from ("row 7", "lanelet 31"), for messages
  std::optional<double> heading;  // rad, the centre line's direction here when known
};

// A clothoid from each point to the next, starting at the point with its heading or the tangent
// of the circle through it and its neighbours and ending at the next with its (so the route meets
// every point); each as wide as the narrower of its ends. InputError naming `source`
// and the point's label where no clothoid joins two points or one turns tighter than
// half its lane's width.
std::vector<Primitive> primitives_through(const std::vector<CentreVertex>& points, const std::string& source);

}  // namespace calmride::scenarios::internal
