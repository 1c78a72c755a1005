// MS vs MA integral plans at equal travel times (the paper's Section V.C
// comparison). Prints a markdown table of D_MS, D_MA, their differences and
// the peak accelerations. Usage: compare_objectives [--paper] [SCENARIO] [T1 T2 ...]
// (--paper: the paper's formulation, "kinematics": "paper"; else the defaults).
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace calmride;
  const bool paper = argc > 1 && std::string(argv[1]) == "--paper";
  if (paper) --argc, ++argv;
  const std::string name = argc > 1 ? argv[1] : scenarios::default_scenario_name;
  std::vector<double> times;
  for (int i = 2; i < argc; ++i) times.push_back(std::atof(argv[i]));
  if (times.empty()) times = {65.0, 69.0, 72.0, 80.0};
  const scenarios::Route route(scenarios::load_scenario(name));
  const planner::IpoptSolver solver;
  std::printf("| T target (s) | plan | W | T (s) | D_MS | D_MA | MSDV ISO Wf | peak ax | peak ay | peak a |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> verdicts;
  for (double t : times) {
    planner::Plan plans[2];
    for (int o = 0; o < 2; ++o) {
      planner::PlannerOptions options;
      options.objective = o == 0 ? planner::Objective::ms : planner::Objective::ma;
      if (paper) options.kinematics = planner::KinematicsModel::paper;
      plans[o] = planner::plan_for_target_time(route, options, t, solver);
      const planner::ComfortMetrics& m = plans[o].metrics;
      std::printf("| %.0f | %s | %.3f | %.2f | %.2f | %.2f | %.3f | %.2f | %.2f | %.2f |\n", t,
                  planner::to_string(options.objective), plans[o].weight, m.travel_time, m.d_ms, m.d_ma, m.msdv_iso_wf,
                  m.peak_ax, m.peak_ay, m.peak_a);
    }
    char line[200];
    std::snprintf(line, sizeof line, "| %.0f | %.1f%% | %.1f%% |", t,
                  100.0 * (1.0 - plans[0].metrics.d_ms / plans[1].metrics.d_ms),
                  100.0 * (plans[0].metrics.d_ma / plans[1].metrics.d_ma - 1.0));
    verdicts.push_back(line);
  }
  std::printf("\n| T (s) | D_MS of MS below MA | D_MA of MS above MA |\n|---|---|---|\n");
  for (const std::string& v : verdicts) std::printf("%s\n", v.c_str());
  return 0;
}
