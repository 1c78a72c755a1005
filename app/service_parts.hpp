#pragma once
// Pieces the run service's commands share (plan, track, drive); internal to app.
#include "run_service.hpp"

#include "calmride/planner/fallback_solver.hpp"
#include "calmride/planner/interior_point.hpp"
#include "calmride/planner/ipopt_solver.hpp"

#include <string>

namespace calmride::app {

// The spec's scenario as a route, bounded for the spec's vehicle when it has one.
scenarios::Route route_for(const PlanSpec& spec);
// The scenario reference a plan records: absolute paths, so its route reloads from anywhere.
std::string recorded_source(scenarios::ScenarioRef scenario);
// The closed loop's options for a route: its surface under the car when it has one.
tracking::SimOptions simulation_on(const scenarios::Route& route);
// The verdict on a tracked plan, with the sickness comparison the spec asks for.
tracking::FeasibilityReport verdict(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec,
                                    const tracking::SimLog& log,
                                    tracking::LaneRule lane_rule = tracking::LaneRule::route_lane);

// The solver the options choose: Ipopt, or calmride's own with Ipopt behind it.
// One per plan: the structure cache of calmride's serves every step of a run.
class ChosenSolver {
 public:
  explicit ChosenSolver(planner::SolverChoice choice) : choice_(choice) {}
  const planner::NlpSolver& get() const {
    return choice_ == planner::SolverChoice::calmride ? static_cast<const planner::NlpSolver&>(own_then_ipopt_)
                                                      : ipopt_;
  }

 private:
  planner::SolverChoice choice_;
  planner::IpoptSolver ipopt_;
  planner::InteriorPointSolver own_;
  planner::FallbackSolver own_then_ipopt_{own_, ipopt_};
};

}  // namespace calmride::app
