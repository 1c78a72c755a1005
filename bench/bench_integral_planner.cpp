// Iterations and solve time of the integral MS and MA problems on a scenario
// (default a12-exit) at a fixed weight, repeated; prints a table. The default
// weights give 69 s on a12-exit (found with calmride plan --target-time 69).
// Usage: bench_integral_planner [SCENARIO] [REPEATS] [WEIGHT_MS] [WEIGHT_MA]
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"

#include <algorithm>
#include <chrono>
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
  std::printf("%-4s %8s %6s %10s %10s %10s %9s %12s %10s\n", "obj", "W", "iters", "median_s", "min_s", "max_s", "T_s",
              "deriv_ms", "value_ms");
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
    // Cost of one derivative pass (gradient + Jacobian + Hessian, as Ipopt asks
    // once per iteration) and one value pass (objective + constraints), at the guess.
    planner::PlanningProblem problem(planner::integral_setup(route, options));
    const Eigen::VectorXd x = problem.initial_guess();
    std::vector<double> grad(problem.num_variables()), g(problem.num_constraints()),
        jac(problem.jacobian_structure().size()), hess(problem.hessian_structure().size()), lambda(g.size(), 0.1);
    const int passes = 50;
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < passes; ++i) {
      problem.set_point(x.data());
      problem.gradient(grad.data());
      problem.jacobian(jac.data());
      problem.hessian(1.0, lambda.data(), hess.data());
    }
    auto t1 = std::chrono::steady_clock::now();
    for (int i = 0; i < passes; ++i) {
      problem.set_point(x.data());
      problem.objective();
      problem.constraints(g.data());
    }
    auto t2 = std::chrono::steady_clock::now();
    const double deriv_ms = std::chrono::duration<double, std::milli>(t1 - t0).count() / passes;
    const double value_ms = std::chrono::duration<double, std::milli>(t2 - t1).count() / passes;
    std::printf("%-4s %8.3f %6d %10.4f %10.4f %10.4f %9.2f %12.3f %10.3f %s\n", planner::to_string(options.objective),
                options.weight, plan.solver.iterations, times[times.size() / 2], times.front(), times.back(),
                plan.travel_time(), deriv_ms, value_ms, plan.solver.status.c_str());
  }
  return 0;
}
