#pragma once
// Internal: what the controllers chase. The planner's own G2 path for a
// continuous plan (quintic pieces through the rows with their heading and
// curvature), else a C2 path through the planned waypoints (a clamped cubic
// spline in chord length); sampled every <= 0.5 m with its exact heading and
// curvature; and the planned schedule on it: cubic Hermite s(t)
// through each waypoint's arc length at its planned time with its planned speed.
// The plan itself is unchanged; only the reference is smooth (docs/TRACKING.md).
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <vector>

namespace calmride::tracking::internal {

class Reference {
 public:
  explicit Reference(const planner::Plan& plan, double max_spacing = 0.5);

  const scenarios::Polyline& path() const { return path_; }
  double duration() const { return times_.back(); }
  double length() const { return path_.length(); }
  // Arc length along the smooth path at which it passes waypoint k (m).
  const std::vector<double>& waypoint_arc_lengths() const { return waypoint_s_; }

  struct Sample {
    double s, v, a;  // m along the path, m/s, m/s^2
  };
  // The schedule at time t; held at the end after the plan's last time.
  Sample at(double t) const;
  // The planned speed at arc length s, linear between the waypoints (m/s).
  double planned_speed_at(double s) const;
  // Largest v^2 |kappa| along the path at the planned speed: the lateral
  // acceleration the waypoints demand when driven continuously (m/s^2), and where (m).
  double peak_lateral_acceleration(double* where = nullptr) const;

 private:
  std::vector<std::size_t> waypoint_sample_;  // index of each waypoint among the path's samples
  scenarios::Polyline path_;
  std::vector<double> times_, speeds_, waypoint_s_;
};

}  // namespace calmride::tracking::internal
