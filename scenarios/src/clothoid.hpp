#pragma once
// Travelling along a curve whose curvature is linear in arc length (a line,
// an arc or a clothoid): closed form for lines and arcs, composite 8-point
// Gauss-Legendre quadrature of the unit tangent for clothoids.
#include "calmride/scenarios/scenario.hpp"

#include <array>
#include <type_traits>

namespace calmride::scenarios::internal {

// Pose after `u` metres from `start`, with curvature `curvature` (1/m, + left)
// at the start changing at `curvature_rate` (1/m^2).
Pose2 advance(const Pose2& start, double curvature, double curvature_rate, double u);

// Integral of f over [a, b] by the 8-point Gauss-Legendre rule on `pieces`
// equal pieces; f returns a double or an Eigen vector.
template <class F>
auto gauss_legendre(const F& f, double a, double b, int pieces) {
  static constexpr std::array<double, 4> nodes{0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                               0.9602898564975363};
  static constexpr std::array<double, 4> weights{0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                                 0.1012285362903763};
  const double half = 0.5 * (b - a) / pieces;
  std::decay_t<decltype(f(a))> sum = f(a) * 0.0;  // evaluated, not an Eigen expression
  for (int i = 0; i < pieces; ++i) {
    const double mid = a + (2 * i + 1) * half;
    for (std::size_t k = 0; k < nodes.size(); ++k)
      sum += (weights[k] * half) * (f(mid - half * nodes[k]) + f(mid + half * nodes[k]));
  }
  return sum;
}

}  // namespace calmride::scenarios::internal
