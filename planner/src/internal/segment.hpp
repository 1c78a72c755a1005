#pragma once
// The per-segment kinematics, written once as a template: evaluated with double
// for values and with Jet<N> for exact first and second derivatives.
#include "calmride/planner/kinematics.hpp"

#include <cmath>

namespace calmride::planner::internal {

template <class T>
struct SegmentKinematics {
  T length, heading_change, curvature, ax, ay, dt;
};

// The station curvature of the continuous model at p0 (Menger: the circle
// through p_prev, p0 and p1), 1/m, + turning left.
template <class T>
T station_curvature(const T p_prev[2], const T p0[2], const T p1[2]) {
  using std::sqrt;
  const T hpx = p0[0] - p_prev[0], hpy = p0[1] - p_prev[1];
  const T hx = p1[0] - p0[0], hy = p1[1] - p0[1];
  const T cx = hpx + hx, cy = hpy + hy;
  return 2.0 * (hpx * hy - hpy * hx) /
         (sqrt(hpx * hpx + hpy * hpy) * sqrt(hx * hx + hy * hy) * sqrt(cx * cx + cy * cy));
}

// p_prev, p0, p1: consecutive waypoints (x, y); v0, v1: speeds at p0 and p1.
// The paper's model (kinematics.hpp); segment_kinematics_in picks either.
template <class T>
SegmentKinematics<T> segment_kinematics(const T p_prev[2], const T p0[2], const T p1[2], const T& v0, const T& v1) {
  using std::atan2;
  using std::sqrt;
  const T hpx = p0[0] - p_prev[0], hpy = p0[1] - p_prev[1];
  const T hx = p1[0] - p0[0], hy = p1[1] - p0[1];
  SegmentKinematics<T> s;
  s.length = sqrt(hx * hx + hy * hy);
  s.heading_change = atan2(hpx * hy - hpy * hx, hpx * hx + hpy * hy);
  s.curvature = s.heading_change / s.length;
  const T v_mean = 0.5 * (v0 + v1);
  s.ay = v_mean * v_mean * s.curvature;
  s.ax = (v1 * v1 - v0 * v0) / (2.0 * s.length);
  s.dt = 2.0 * s.length / (v0 + v1);
  return s;
}

// Segment k in the given model: the continuous one has the station curvature at
// p0 and the path's lateral acceleration there, v0^2 kappa (heading_change stays the paper's).
template <class T>
SegmentKinematics<T> segment_kinematics_in(KinematicsModel model, const T p_prev[2], const T p0[2], const T p1[2],
                                           const T& v0, const T& v1) {
  SegmentKinematics<T> s = segment_kinematics(p_prev, p0, p1, v0, v1);
  if (model == KinematicsModel::continuous) {
    s.curvature = station_curvature(p_prev, p0, p1);
    s.ay = v0 * v0 * s.curvature;
  }
  return s;
}

}  // namespace calmride::planner::internal
