#pragma once
// The per-segment kinematics, written once as a template: evaluated with double
// for values and with Jet<N> for exact first and second derivatives.
#include <cmath>

namespace calmride::planner::internal {

template <class T>
struct SegmentKinematics {
  T length, heading_change, curvature, ax, ay, dt;
};

// p_prev, p0, p1: consecutive waypoints (x, y); v0, v1: speeds at p0 and p1.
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

}  // namespace calmride::planner::internal
