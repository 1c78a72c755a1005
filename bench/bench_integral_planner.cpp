// Iterations and solve time of the integral MS and MA problems on a scenario
// (default a12-exit) at a fixed weight, repeated; prints a table. The default
// weights give 69 s on a12-exit (found with calmride plan --target-time 69).
// Usage: bench_integral_planner [SCENARIO] [REPEATS] [WEIGHT_MS] [WEIGHT_MA]
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace calmride;
  const std::string name = argc > 1 ? argv[1] : scenarios::default_scenario_name;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const double weights[2] = {argc > 3 ? std::atof(argv[3]) : 8.463, argc > 4 ? std::atof(argv[4]) : 10.317};
  const scenarios::Route route(scenarios::load_scenario(name));
  const planner::IpoptSolver solver;
  std::printf("scenario %s, %zu stations, %d repeats\n", name.c_str(), route.stations().size(), repeats);
  std::printf("%-4s %8s %6s %10s %10s %10s %9s\n", "obj", "W", "iters", "median_s", "min_s", "max_s", "T_s");
  for (int o = 0; o < 2; ++o) {
    planner::PlannerOptions options;
    options.objective = o == 0 ? planner::Objective::ms : planner::Objective::ma;
    options.weight = weights[o];
    std::vector<double> times;
    planner::Plan plan;
    for (int r = 0; r < repeats; ++r) {
      plan = planner::plan_integral(route, options, solver);
      times.push_back(plan.solver.solve_time_s);
    }
    std::sort(times.begin(), times.end());
    std::printf("%-4s %8.3f %6d %10.4f %10.4f %10.4f %9.2f %s\n", planner::to_string(options.objective), options.weight,
                plan.solver.iterations, times[times.size() / 2], times.front(), times.back(), plan.travel_time(),
                plan.solver.status.c_str());
  }
  return 0;
}
