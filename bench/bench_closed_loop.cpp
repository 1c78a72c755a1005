// Closed-loop tracking of a plan (default: the a12-exit MS plan at 69 s, planned
// here) for every controller x model pair: real-time factor of the simulation
// (1 kHz physics) and the tracking and comfort figures, as a markdown table; then
// the MPC's cost against the LQR's (wall time ratio) and its QP solve times.
// Usage: bench_closed_loop [RUN_DIR]   (a directory written by calmride plan)
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

using namespace calmride;

struct Drive {
  tracking::SimLog log;
  tracking::FeasibilityReport report;
};

// Best of two runs' wall time: the first also pays for warming up.
Drive drive(const planner::Plan& plan, const scenarios::Route& route, const vehicle::VehicleParams& params,
            tracking::Controller c, vehicle::Model m) {
  Drive d{tracking::simulate(plan, params, m, c, tracking::Gains{}), {}};
  const double first_wall = d.log.wall_time_s;
  d.log = tracking::simulate(plan, params, m, c, tracking::Gains{});
  d.log.wall_time_s = std::min(d.log.wall_time_s, first_wall);
  d.report = tracking::analyse(plan, route, params, d.log);
  return d;
}

int main(int argc, char** argv) {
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
  std::map<std::pair<tracking::Controller, vehicle::Model>, Drive> drives;
  for (const auto& name : tracking::controller_names)
    for (vehicle::Model m : {vehicle::Model::raycast, vehicle::Model::tire}) {
      const tracking::Controller c = name.value;
      const Drive& d = drives[{c, m}] = drive(plan, route, params, c, m);
      const tracking::FeasibilityReport& r = d.report;
      std::printf("| %s | %s | %.0f | %.3f | %.3f | %.3f | %.4f | %.2f (%+.1f%%) | %.2f (%+.1f%%) | %.2f | %s |\n",
                  tracking::to_string(c), vehicle::to_string(m), d.log.stop_time / d.log.wall_time_s,
                  r.rms_lateral_error, r.max_lateral_error, r.rms_speed_error, r.rms_heading_error, r.d_ms.achieved,
                  100.0 * (r.d_ms.achieved / r.d_ms.planned - 1.0), r.d_ma.achieved,
                  100.0 * (r.d_ma.achieved / r.d_ma.planned - 1.0), r.max_friction_use,
                  r.feasible ? "feasible" : ("infeasible: " + r.reasons.front()).c_str());
    }
  std::printf("\n| model | MPC / LQR wall time | MPC solves | median ms | p99 ms | max ms | iterations mean, max |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (vehicle::Model m : {vehicle::Model::raycast, vehicle::Model::tire}) {
    const Drive &mpc = drives[{tracking::Controller::mpc, m}], &lqr = drives[{tracking::Controller::lqr, m}];
    const tracking::ControllerStatistics& st = *mpc.log.controller;
    std::printf("| %s | %.2f | %d | %.4f | %.4f | %.4f | %.2f, %d |\n", vehicle::to_string(m),
                mpc.log.wall_time_s / lqr.log.wall_time_s, st.solves, st.solve_ms_median, st.solve_ms_p99,
                st.solve_ms_max, st.iterations_mean, st.iterations_max);
  }
  return 0;
}
