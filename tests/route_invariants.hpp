#pragma once
// The route-continuity invariant every route in the suite is held to: consecutive
// stations lie at most 1.02 Delta-s apart, and between them the heading turns by the
// integral of the curvature and the position moves by the integral of the heading
// (both on 5 cm steps of Route::at). A hidden jump, sideways or in heading, moves the
// route without its curvature and breaks the second or the third.
#include "calmride/scenarios/route.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace calmride::test {

inline void expect_continuous(const scenarios::Route& route, const std::string& what) {
  const auto& st = route.stations();
  int reported = 0;
  for (std::size_t k = 1; k < st.size() && reported < 3; ++k) {
    const double s0 = st[k - 1].s, ds = st[k].s - s0;
    const int n = std::max(1, static_cast<int>(std::ceil(ds / 0.05)));
    scenarios::CentrePoint a = route.at(s0);
    double heading = a.heading, x = a.x, y = a.y, turn_slack = 0.0, position_slack = 0.0;
    for (int i = 1; i <= n; ++i) {
      const scenarios::CentrePoint b = route.at(s0 + ds * i / n);
      const double h = ds / n, turn = 0.5 * (a.curvature + b.curvature) * h;
      x += h * std::cos(heading + 0.5 * turn), y += h * std::sin(heading + 0.5 * turn);
      heading += turn;
      turn_slack += 0.5 * std::abs(b.curvature - a.curvature) * h;  // a curvature step inside the sub-step
      position_slack += turn_slack * h;                             // and the heading it leaves behind
      a = b;
    }
    const scenarios::CentrePoint& end = st[k].centre;
    const double distance = std::hypot(end.x - st[k - 1].centre.x, end.y - st[k - 1].centre.y);
    const double miss = std::hypot(end.x - x, end.y - y), turn_error = std::abs(end.heading - heading);
    const bool ok = distance <= 1.02 * ds && miss <= scenarios::kMaxJoinGap + position_slack + 1e-4 &&
                    turn_error <= scenarios::kMaxJoinTurn + turn_slack + 1e-6;
    if (!ok) ++reported;
    EXPECT_TRUE(ok) << what << ": stations " << k - 1 << " -> " << k << " at s = " << s0 << ": distance " << distance
                    << " m for ds " << ds << ", " << miss << " m from where the heading leads, heading " << turn_error
                    << " rad off the curvature's integral";
  }
}

}  // namespace calmride::test
