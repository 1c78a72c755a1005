#pragma once
// Small builders shared by the test suites.
#include "calmride/planner/integral.hpp"

#include <functional>

namespace calmride::test {

inline planner::PlannerOptions options_for(planner::Objective objective, double weight) {
  planner::PlannerOptions o;
  o.objective = objective;
  o.weight = weight;
  return o;
}

// A plan along the lane centre with speed(s) at each station: a known reference drive.
inline planner::Plan centre_plan(const scenarios::Route& route, const std::function<double(double)>& speed) {
  std::vector<double> s, offsets, speeds;
  for (const scenarios::Station& st : route.stations())
    s.push_back(st.s), offsets.push_back(0.0), speeds.push_back(speed(st.s));
  return planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                                planner::initial_previous_point(route, planner::KinematicsModel::paper));
}

}  // namespace calmride::test
