#include "lane_transition.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::scenarios::internal {
namespace {

// 1 - h(u) and its first two derivatives in u, h(u) = 10 u^3 - 15 u^4 + 6 u^5.
SProfile fade(double u) {
  const double u2 = u * u;
  return {1.0 - u2 * u * (10.0 - 15.0 * u + 6.0 * u2), -30.0 * u2 * (1.0 - 2.0 * u + u2),
          -60.0 * u * (1.0 - 3.0 * u + 2.0 * u2)};
}

// |t''| of the correction at u in [0, 1] of a transition of `length` on side +1.
double added_curvature(const SProfile& jump, double length, double u) {
  LaneTransition t{0.0, length, 1, jump};
  return std::abs(t.correction(u * length, true).d2);
}

}  // namespace

SProfile LaneTransition::correction(double s, bool after) const {
  const double x = s - at;  // signed: the linear term carries the slope's step on either side
  if (x * side < 0.0 || std::abs(x) >= length || (x == 0.0 && after != (side > 0))) return {};
  const SProfile g = fade(std::abs(x) / length);
  // d/ds of g(|x| / length): side / length per d/du (|x| = side x on this side).
  const double g1 = g.d1 * side / length, g2 = g.d2 / (length * length);
  const double e = jump.v + jump.d1 * x, e1 = jump.d1;
  return {g.v * e, g1 * e + g.v * e1, g2 * e + 2.0 * g1 * e1};
}

SProfile correction(const std::vector<LaneTransition>& transitions, double s, bool after) {
  SProfile sum;
  for (const LaneTransition& t : transitions) {
    const SProfile c = t.correction(s, after);
    sum.v += c.v, sum.d1 += c.d1, sum.d2 += c.d2;
  }
  return sum;
}

double transition_length(const SProfile& jump) {
  constexpr int kSamples = 200;
  for (double length = kMinTransition; length <= kMaxTransition; length *= 1.02) {
    double worst = 0.0;
    for (int i = 0; i <= kSamples; ++i) worst = std::max(worst, added_curvature(jump, length, double(i) / kSamples));
    if (worst <= kTransitionCurvature) return length;
  }
  return 0.0;
}

}  // namespace calmride::scenarios::internal
