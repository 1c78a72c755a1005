#pragma once
// Kinematics of a waypoint sequence. Segment k runs from waypoint k to k+1, of
// chord length d_k, and in both models
//   a_x,k = (v_{k+1}^2 - v_k^2) / (2 d_k),  dt_k = 2 d_k / (v_k + v_{k+1}).
// `paper` (the paper's Section II.A): the heading change dpsi_k is the signed
// angle from the previous segment's direction to its own (atan2 form; for k = 0
// the previous segment starts at `previous`), the segment's curvature
// kappa_k = dpsi_k / d_k, and a_y,k = ((v_k + v_{k+1}) / 2)^2 kappa_k: a polyline
// whose heading turns at the stations, each turn spread over one segment.
// `continuous`: the path is the G2 curve through the waypoints with, at each
// station, the curvature of the circle through it and its neighbours (Menger:
// kappa_k = 2 (h_{k-1} x h_k) / (|h_{k-1}| |h_k| |h_{k-1} + h_k|), h_k = p_{k+1} - p_k)
// and the heading a curvature linear between stations gives (at station 0 the
// circle's tangent); a_y,k = v_k^2 kappa_k is the path's lateral acceleration at
// the segment's start (docs/PLANNER.md).
#include "calmride/core/enum_names.hpp"
#include "calmride/planner/comfort.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace calmride::planner {

enum class KinematicsModel { paper, continuous };
inline constexpr std::array<core::EnumName<KinematicsModel>, 2> kinematics_model_names{
    {{"paper", KinematicsModel::paper}, {"continuous", KinematicsModel::continuous}}};
const char* to_string(KinematicsModel model);

struct Kinematics {
  // Per segment (size N - 1):
  std::vector<double> length;          // d_k, m
  std::vector<double> heading;         // rad, direction of segment k
  std::vector<double> heading_change;  // dpsi_k, rad, positive left
  std::vector<double> curvature;       // 1/m
  std::vector<double> ax, ay;          // m/s^2
  std::vector<double> dt;              // s
  // Per waypoint (size N):
  std::vector<double> time;  // s since the first waypoint
  // The path's heading and curvature at each waypoint: continuous, the station
  // values above (the last station holds the last segment's direction and the
  // curvature before it); paper, those of the segment that starts there (the last one's at the end).
  std::vector<double> station_heading, station_curvature;
  double travel_time = 0.0;  // s

  AccelerationSeries series() const { return {dt, ax, ay}; }
};

// points: N >= 2 waypoints (m); speeds: N positive speeds (m/s); previous: the
// point before the first waypoint.
Kinematics compute_kinematics(const std::vector<Eigen::Vector2d>& points, const std::vector<double>& speeds,
                              const Eigen::Vector2d& previous, KinematicsModel model = KinematicsModel::paper);

}  // namespace calmride::planner
