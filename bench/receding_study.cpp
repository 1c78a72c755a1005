// The nine (Tp, Np) configurations of the paper's Table I, both objectives, on
// a scenario (default a12-exit).
//   receding_study timing [SCENARIO]   fixed W (the integral 69 s MA / 75 s MS
//       weights): per configuration the step solve time median/p99/max, Ts/p99,
//       fallbacks.
//   receding_study results [SCENARIO] [T_MA] [T_MS]   every configuration at
//       equal travel time (default 69 s MA, 75 s MS, as in the paper): D_MS,
//       D_MA, the loss against the integral planner at the same time, peaks.
// A leading --paper plans in the paper's formulation ("kinematics": "paper").
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/receding.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
  using namespace calmride;
  using namespace calmride::planner;
  const bool paper = argc > 1 && std::strcmp(argv[1], "--paper") == 0;
  if (paper) --argc, ++argv;
  const bool results = argc > 1 && std::strcmp(argv[1], "results") == 0;
  const std::string name = argc > 2 ? argv[2] : scenarios::default_scenario_name;
  const double target[2] = {argc > 4 ? std::atof(argv[4]) : 75.0, argc > 3 ? std::atof(argv[3]) : 69.0};  // ms, ma
  const double fixed_weight[2] = {5.542, 10.317};  // integral weights for 75 s (MS) and 69 s (MA) on a12-exit
  const scenarios::Route route(scenarios::load_scenario(name));
  const IpoptSolver solver;
  const double configs[9][2] = {{3, 30}, {3, 15}, {3, 6}, {4, 40}, {4, 20}, {4, 8}, {5, 50}, {5, 25}, {5, 10}};
  if (results)
    std::printf(
        "| obj | Tp | Ts | Np | W | T (s) | D_MS | D_MA | loss vs integral | peak ax | peak ay | peak a | fallbacks |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  else
    std::printf(
        "| obj | Tp | Ts | Np | W | steps | median ms | p90 ms | p99 ms | max ms | Ts/p99 | fallbacks | T (s) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int o = 0; o < 2; ++o) {
    PlannerOptions options;
    options.objective = o == 0 ? Objective::ms : Objective::ma;
    options.weight = fixed_weight[o];
    if (paper) options.kinematics = KinematicsModel::paper;
    Plan integral;
    if (results) {
      integral = plan_for_target_time(route, options, target[o], solver);
      const double d = o == 0 ? integral.metrics.d_ms : integral.metrics.d_ma;
      std::printf("| %s | integral | | | %.3f | %.2f | %.2f | %.2f | | %.2f | %.2f | %.2f | |\n",
                  to_string(options.objective), integral.weight, integral.travel_time(), integral.metrics.d_ms,
                  integral.metrics.d_ma, integral.metrics.peak_ax, integral.metrics.peak_ay, integral.metrics.peak_a);
      (void)d;
    }
    for (const auto& c : configs) {
      RecedingOptions rh;
      rh.preview_time = c[0];
      rh.horizon = static_cast<int>(c[1]);
      if (results) {
        const Plan p = plan_receding_for_target_time(route, options, rh, target[o], solver);
        const double d = o == 0 ? p.metrics.d_ms : p.metrics.d_ma;
        const double d_ref = o == 0 ? integral.metrics.d_ms : integral.metrics.d_ma;
        std::printf("| %s | %.0f | %.1f | %d | %.3f | %.2f | %.2f | %.2f | %+.1f%% | %.2f | %.2f | %.2f | %d |\n",
                    to_string(options.objective), rh.preview_time, rh.sampling_time(), rh.horizon, p.weight,
                    p.travel_time(), p.metrics.d_ms, p.metrics.d_ma, 100.0 * (d / d_ref - 1.0), p.metrics.peak_ax,
                    p.metrics.peak_ay, p.metrics.peak_a, p.receding->fallbacks);
      } else {
        const Plan p = plan_receding(route, options, rh, solver);
        const RecedingReport& r = *p.receding;
        std::printf("| %s | %.0f | %.1f | %d | %.3f | %d | %.2f | %.2f | %.2f | %.2f | %.1f | %d | %.2f |\n",
                    to_string(options.objective), rh.preview_time, rh.sampling_time(), rh.horizon, options.weight,
                    r.steps, r.step_ms_median, r.step_ms_p90, r.step_ms_p99, r.step_ms_max, r.realtime_margin(),
                    r.fallbacks, p.travel_time());
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
