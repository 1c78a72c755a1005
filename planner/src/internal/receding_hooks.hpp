#pragma once
// Inspection and failure-injection hooks of the receding-horizon loop (tests only).
#include "calmride/planner/receding.hpp"

#include <functional>
#include <vector>

namespace calmride::planner::internal {

// One step as solved: where it started, the stations, the solution (empty on
// failure) and the filter states it predicts at its first station.
struct StepRecord {
  int step = 0;
  HorizonStart start;
  std::vector<double> stations;  // m
  SolveResult result;
  std::vector<double> offsets, speeds;  // solution at the stations (if usable)
  FilterStates predicted_next;          // MS: solution's states at station 1 (if usable)
  bool fallback = false;
};

struct RecedingHooks {
  // These steps (0-based) are solved with an iteration limit of 1, so they fail
  // and exercise the fallback.
  std::vector<int> inject_failures;
  std::function<void(const StepRecord&)> on_step;  // called after every step
};

Plan plan_receding(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                   const NlpSolver& solver, const RecedingHooks& hooks);

}  // namespace calmride::planner::internal
