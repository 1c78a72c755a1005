// Is a plan that beats the integral optimum a sign of a local optimum, or of
// comparing D on two discretisations? Puts the plan of RUN_DIR (e.g. a
// receding-horizon plan, one row per executed step) onto the integral
// problem's stations (offset and speed linearly interpolated in s) and prints
// the integral objective J = D + W T there, then Ipopt's optimum from the
// default initial guess and from that plan. Usage: integral_from_plan RUN_DIR W
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/kinematics.hpp"
#include "calmride/planner/problem.hpp"
#include "calmride/planner/integral.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

using namespace calmride;
using namespace calmride::planner;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: integral_from_plan RUN_DIR W\n");
    return 2;
  }
  const Plan plan = output::RunDirectory(argv[1]).read_plan();
  const scenarios::Route route(scenarios::load_scenario(plan.scenario_source));
  PlannerOptions options;
  options.objective = plan.objective;
  options.weight = std::atof(argv[2]);
  PlanningProblem problem(integral_setup(route, options));
  auto report = [&](const Eigen::VectorXd& x, const char* what) {
    problem.set_point(x.data());
    const double j = problem.objective();
    double t = 0.0;
    for (double dt : compute_kinematics(problem.waypoints(x), problem.speeds(x), problem.setup().previous_point).dt)
      t += dt;
    std::printf("%-34s J %10.3f   T %8.3f s   D = J - W T %9.3f\n", what, j, t, j - options.weight * t);
  };
  Eigen::VectorXd x = problem.initial_guess();
  const ProblemSetup& setup = problem.setup();
  for (int k = 0; k < problem.stations(); ++k) {
    const double s = route.stations()[static_cast<std::size_t>(k)].s;
    std::size_t i = 1;
    while (i + 1 < plan.rows.size() && plan.rows[i].s < s) ++i;
    const PlanRow &a = plan.rows[i - 1], &b = plan.rows[i];
    const double u = std::clamp((s - a.s) / std::max(1e-9, b.s - a.s), 0.0, 1.0);
    const std::size_t n = static_cast<std::size_t>(k);
    x(problem.y_index(k)) = std::clamp(a.offset + u * (b.offset - a.offset), setup.y_lo[n], setup.y_hi[n]);
    x(problem.v_index(k)) = std::clamp(a.v + u * (b.v - a.v), setup.v_lo[n], setup.v_hi[n]);
  }
  problem.complete_states(x);
  std::printf("the plan on its own segments       J %10.3f   T %8.3f s   D %9.3f\n",
              plan.metrics.d_ms * (plan.objective == Objective::ms) +
                  plan.metrics.d_ma * (plan.objective == Objective::ma) + options.weight * plan.travel_time(),
              plan.travel_time(), plan.objective == Objective::ms ? plan.metrics.d_ms : plan.metrics.d_ma);
  report(x, "the plan on the integral stations");
  const IpoptSolver solver;
  report(solver.solve(problem, problem.initial_guess(), options.solver).x, "optimum from the default guess");
  report(solver.solve(problem, x, options.solver).x, "optimum from the plan");
  return 0;
}
