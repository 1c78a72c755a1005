#pragma once
// Problem set-up from route stations, shared by the integral and receding planners.
#include "calmride/planner/integral.hpp"

#include <vector>

namespace calmride::planner::internal {

// Geometry and bounds from the route at the given stations (metres along the
// centre line): centre points, normals, lateral and speed bounds; nothing fixed.
ProblemSetup station_setup(const scenarios::Route& route, const std::vector<double>& stations,
                           const PlannerOptions& options);

// Applies the end conditions to a set-up whose last station is the route end:
// a fixed final offset through the bounds of y_{N-1} (and y_{N-2} when the
// heading is aligned), or with a free offset the end row y_{N-2} = y_{N-1}.
// With only two stations (the last receding-horizon step) a free offset is tied
// to the fixed y_0, and a fixed one cannot also be aligned. InputError
// (naming the route's source) if a fixed offset lies outside the lateral bounds.
// Continuous kinematics with a fixed, aligned end also fixes y_{N-3}: the last
// station's curvature is then the lane's there (at that offset).
void apply_end_conditions(ProblemSetup& setup, const EndConditions& end, const scenarios::Route& route);

// Continuous kinematics: fixes y_1 where station 1's normal meets the circle
// through previous_point and station 0 of the given curvature (1/m, + left), so
// the path leaves station 0 with the car's heading and curvature (previous_point
// lies on the car's circle). No-op for the paper's model, when y_1 is fixed already
// (the end is that close), or when the circle meets station 1 outside y_1's bounds:
// the car cannot go on along it, and y_1 is left free (its curvature steps).
void pin_start_curvature(ProblemSetup& setup, double curvature);

}  // namespace calmride::planner::internal
