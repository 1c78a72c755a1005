#pragma once
// A smooth transition over a step in a lane centre's lateral position t (or in
// its slope) where an OpenDRIVE record starts: on one side of the step, over
// `length` m of road, t becomes
//   t + (1 - h(|s - at| / length)) (jump.v + jump.d1 (s - at)),
// h the quintic smoothstep (h, h', h'' = 0 at 0 and h = 1, h', h'' = 0 at 1), so
// the route meets the other side's value and slope at the step and the file's
// lane, with its curvature, where the transition ends. Documented in docs/SCENARIOS.md.
#include "calmride/scenarios/opendrive.hpp"

#include <vector>

namespace calmride::scenarios::internal {

using opendrive::SProfile;

constexpr double kMinStep = 1e-3;              // m of t, or of dt/ds: smaller steps are left as they are
constexpr double kTransitionCurvature = 2e-3;  // 1/m: the most |t''| a transition adds (0.39 m/s^2 at 50 km/h)
constexpr double kMinTransition = 10.0;        // m
constexpr double kMaxTransition = 500.0;       // m: a step needing more is refused

struct LaneTransition {
  double at = 0.0;      // m, road station of the step
  double length = 0.0;  // m, along the road
  int side = 1;         // +1: over [at, at + length]; -1: over [at - length, at]
  SProfile jump;        // at `at`: the other side's t and dt/ds minus this side's (d2 unused)
  // The correction to t and its derivatives d/ds, d2/ds2 at road station s (zero
  // outside); at the step itself, `after` picks the side as profile_at does.
  SProfile correction(double s, bool after) const;
};

// The sum of every transition's correction at s.
SProfile correction(const std::vector<LaneTransition>& transitions, double s, bool after);

// The shortest length >= kMinTransition (on a 2 % grid) whose added |t''| stays within
// kTransitionCurvature; 0 when even kMaxTransition does not.
double transition_length(const SProfile& jump);

}  // namespace calmride::scenarios::internal
