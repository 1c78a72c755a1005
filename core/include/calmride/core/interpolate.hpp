#pragma once
// Linear interpolation in sorted tables and on angles.
#include "calmride/core/constants.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace calmride::core {

// Where x falls in a table sorted by key: the rows `lower` and `upper`
// (upper = lower + 1 inside the table) and the fraction in [0, 1] between
// them. Before the first key both rows are the first, beyond the last both are
// the last (fraction 0): values are held beyond the ends.
struct Bracket {
  std::size_t lower = 0, upper = 0;
  double fraction = 0.0;
};

// `rows`: a random-access range of size >= 1; key(row) -> double, non-decreasing.
template <class Rows, class Key>
Bracket bracket(const Rows& rows, double x, Key key) {
  const std::size_t n = rows.size();
  const auto it =
      std::upper_bound(rows.begin(), rows.end(), x, [&](double v, const auto& row) { return v < key(row); });
  const std::size_t after = static_cast<std::size_t>(it - rows.begin());
  if (after == 0) return {0, 0, 0.0};
  if (after == n) return {n - 1, n - 1, 0.0};
  const double a = key(rows[after - 1]), b = key(rows[after]);
  return {after - 1, after, b > a ? std::clamp((x - a) / (b - a), 0.0, 1.0) : 0.0};
}

// A sorted vector of keys.
template <class Vector>
Bracket bracket(const Vector& keys, double x) {
  return bracket(keys, x, [](double k) { return k; });
}

inline double lerp(double a, double b, double u) { return a + u * (b - a); }

// Angle to (-pi, pi].
inline double wrap_angle(double angle) {
  angle = std::fmod(angle + kPi, kTwoPi);
  if (angle <= 0.0) angle += kTwoPi;
  return angle - kPi;
}

// From angle a towards b the short way round (rad).
inline double lerp_angle(double a, double b, double u) { return a + u * std::remainder(b - a, kTwoPi); }

// The q-quantile of sorted values by the nearest-rank method; 0 for none.
inline double nearest_rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

}  // namespace calmride::core
