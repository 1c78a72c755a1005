#pragma once
// Problem set-up from route stations, shared by the integral and receding planners.
#include "calmride/planner/integral.hpp"

#include <vector>

namespace calmride::planner::internal {

// Geometry and bounds from the route at the given stations (metres along the
// centre line): centre points, normals, lateral and speed bounds; nothing fixed.
ProblemSetup station_setup(const scenarios::Route& route, const std::vector<double>& stations,
                           const PlannerOptions& options);

}  // namespace calmride::planner::internal
