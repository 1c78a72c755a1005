#pragma once
// An independent collision reference for the world-check tests: oriented rectangles
// as corners and the separating-axis test, sharing no code with scenarios/shapes.
#include <Eigen/Core>

#include <array>
#include <cmath>

namespace calmride::test {

using Corners = std::array<Eigen::Vector2d, 4>;

inline Corners corners(double cx, double cy, double heading, double length, double width) {
  const Eigen::Vector2d c(cx, cy), f(std::cos(heading), std::sin(heading)), l(-f.y(), f.x());
  return {c + 0.5 * length * f + 0.5 * width * l, c - 0.5 * length * f + 0.5 * width * l,
          c - 0.5 * length * f - 0.5 * width * l, c + 0.5 * length * f - 0.5 * width * l};
}

// Two convex quadrilaterals overlap unless some edge normal separates them.
inline bool sat_overlap(const Corners& a, const Corners& b) {
  for (const Corners* q : {&a, &b})
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d e = (*q)[(i + 1) % 4] - (*q)[i], axis(-e.y(), e.x());
      double a_lo = 1e300, a_hi = -1e300, b_lo = 1e300, b_hi = -1e300;
      for (const Eigen::Vector2d& p : a) a_lo = std::min(a_lo, p.dot(axis)), a_hi = std::max(a_hi, p.dot(axis));
      for (const Eigen::Vector2d& p : b) b_lo = std::min(b_lo, p.dot(axis)), b_hi = std::max(b_hi, p.dot(axis));
      if (a_hi < b_lo || b_hi < a_lo) return false;
    }
  return true;
}

}  // namespace calmride::test
