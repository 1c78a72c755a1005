#pragma once
// Kinematics of a waypoint sequence (the paper's Section II.A). Segment k runs
// from waypoint k to k+1. Its heading change is the signed angle from the
// previous segment's direction to its own (atan2 form; for k = 0 the previous
// segment starts at `previous`), so every segment has a curvature
// kappa_k = dpsi_k / d_k, and
//   a_x,k = (v_{k+1}^2 - v_k^2) / (2 d_k),  a_y,k = ((v_k + v_{k+1}) / 2)^2 kappa_k,
//   dt_k = 2 d_k / (v_k + v_{k+1}).
#include "calmride/planner/comfort.hpp"

#include <Eigen/Core>

#include <vector>

namespace calmride::planner {

struct Kinematics {
  // Per segment (size N - 1):
  std::vector<double> length;     // d_k, m
  std::vector<double> heading;    // rad, direction of segment k
  std::vector<double> heading_change;  // dpsi_k, rad, positive left
  std::vector<double> curvature;  // 1/m
  std::vector<double> ax, ay;     // m/s^2
  std::vector<double> dt;         // s
  // Per waypoint (size N):
  std::vector<double> time;       // s since the first waypoint
  double travel_time = 0.0;       // s

  AccelerationSeries series() const { return {dt, ax, ay}; }
};

// points: N >= 2 waypoints (m); speeds: N positive speeds (m/s); previous: the
// point before the first waypoint.
Kinematics compute_kinematics(const std::vector<Eigen::Vector2d>& points, const std::vector<double>& speeds,
                              const Eigen::Vector2d& previous);

}  // namespace calmride::planner
