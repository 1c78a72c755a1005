// Closed-loop tracking of a plan (default: the a12-exit MS plan at 69 s, planned
// here) for every controller x model pair: real-time factor of the simulation
// (1 kHz physics) and the tracking and comfort figures, as a markdown table.
// Usage: bench_closed_loop [RUN_DIR]   (a directory written by calmride plan)
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  using namespace calmride;
  planner::Plan plan;
  std::string scenario = scenarios::default_scenario_name;
  if (argc > 1) {
    plan = output::RunDirectory(argv[1]).read_plan();
    scenario = plan.scenario_source;
  } else {
    const scenarios::Route route(scenarios::load_scenario(scenario));
    plan = planner::plan_for_target_time(route, planner::PlannerOptions{}, 69.0, planner::IpoptSolver{});
  }
  const scenarios::Route route(scenarios::load_scenario(scenario));
  const vehicle::VehicleParams params;
  std::printf("plan: %s, %s, T = %.2f s, D_MS %.2f, D_MA %.2f\n\n", plan.scenario.c_str(),
              planner::to_string(plan.objective), plan.travel_time(), plan.metrics.d_ms, plan.metrics.d_ma);
  std::printf(
      "| controller | model | x real time | lat RMS (m) | lat max (m) | speed RMS (m/s) | heading RMS (rad) | D_MS "
      "achieved (planned %.1f) | D_MA achieved (planned %.1f) | max friction use | verdict |\n",
      plan.metrics.d_ms, plan.metrics.d_ma);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (tracking::Controller c :
       {tracking::Controller::stanley, tracking::Controller::pure_pursuit, tracking::Controller::lqr})
    for (vehicle::Model m : {vehicle::Model::raycast, vehicle::Model::tire}) {
      tracking::SimLog log = tracking::simulate(plan, params, m, c, tracking::Gains{});
      const double first_wall = log.wall_time_s;  // best of two: the first run also pays for warming up
      log = tracking::simulate(plan, params, m, c, tracking::Gains{});
      log.wall_time_s = std::min(log.wall_time_s, first_wall);
      const tracking::FeasibilityReport r = tracking::analyse(plan, route, params, log);
      std::printf("| %s | %s | %.0f | %.3f | %.3f | %.3f | %.4f | %.2f (%+.1f%%) | %.2f (%+.1f%%) | %.2f | %s |\n",
                  tracking::to_string(c), vehicle::to_string(m), log.stop_time / log.wall_time_s, r.rms_lateral_error,
                  r.max_lateral_error, r.rms_speed_error, r.rms_heading_error, r.d_ms.achieved,
                  100.0 * (r.d_ms.achieved / r.d_ms.planned - 1.0), r.d_ma.achieved,
                  100.0 * (r.d_ma.achieved / r.d_ma.planned - 1.0), r.max_friction_use,
                  r.feasible ? "feasible" : ("infeasible: " + r.reasons.front()).c_str());
    }
  return 0;
}
