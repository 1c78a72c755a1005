// A 69 s drive with calmride's receding-horizon planner in the loop (a12-exit,
// MS, W 7, Tp 5 s, Ts 0.2 s, the tire model, Stanley; no deadline, so both
// solvers drive the same plans): wall time, the time spent planning (the sum of
// the solves' latencies) and its share, per solver.
// Usage: bench_drive [REPEATS=1]
#include "run_service.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace calmride;

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  for (const planner::SolverChoice solver : {planner::SolverChoice::ipopt, planner::SolverChoice::calmride}) {
    app::DriveSpec spec;
    spec.plan.scenario = scenarios::parse_scenario_ref("a12-exit");
    spec.plan.weight = 7.0;
    spec.plan.request.mode = planner::PlanMode::rh;
    spec.plan.solver = solver;
    spec.deadline_ms = 1e9;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const app::DriveResult r = app::drive(spec);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      double planning = 0.0;
      for (const planner::ReplanRecord& p : r.replans) planning += p.latency_ms / 1000.0;
      std::printf(
          "%-8s travel time %.2f s, %zu re-plans: wall %.2f s, planning %.2f s (%.0f %%), the whole drive %.0fx real "
          "time\n",
          planner::to_string(solver), r.executed.travel_time(), r.replans.size(), wall, planning,
          100.0 * planning / wall, r.tracked.log.stop_time / wall);
    }
  }
  return 0;
}
