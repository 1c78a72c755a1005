#pragma once
// The route-continuity invariant every route in the suite is held to: consecutive
// stations lie at most 1.02 Delta-s apart, each where the one before it and the mean
// heading put it, and the heading turns by the curvature times Delta-s (trapezoid
// rule, within half the curvature's change, which a joint between pieces may take
// anywhere in the interval). A hidden sideways jump breaks the first or the second.
#include "calmride/scenarios/route.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace calmride::test {

inline void expect_continuous(const scenarios::Route& route, const std::string& what) {
  const auto& st = route.stations();
  int reported = 0;
  for (std::size_t k = 1; k < st.size() && reported < 3; ++k) {
    const scenarios::CentrePoint &a = st[k - 1].centre, &b = st[k].centre;
    const double ds = st[k].s - st[k - 1].s, dk = std::abs(b.curvature - a.curvature);
    const double distance = std::hypot(b.x - a.x, b.y - a.y), mean = 0.5 * (a.heading + b.heading);
    const double off_track = std::abs(-(b.x - a.x) * std::sin(mean) + (b.y - a.y) * std::cos(mean));
    const double turn_error = std::abs(b.heading - a.heading - 0.5 * (a.curvature + b.curvature) * ds);
    const bool ok = distance <= 1.02 * ds && off_track <= scenarios::kMaxJoinGap + dk * ds * ds / 4.0 + 1e-4 &&
                    turn_error <= scenarios::kMaxJoinTurn + 0.5 * dk * ds + 1e-6;
    if (!ok) ++reported;
    EXPECT_TRUE(ok) << what << ": stations " << k - 1 << " -> " << k << " at s = " << st[k - 1].s << ": distance "
                    << distance << " m for ds " << ds << ", off the mean heading by " << off_track
                    << " m, heading change off the curvature's by " << turn_error << " rad";
  }
}

}  // namespace calmride::test
