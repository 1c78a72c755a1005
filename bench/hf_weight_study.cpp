// The high-frequency term's weight, studied: MS plans at T = 69 s on a12-exit
// for jerk_weight 0 ... 0.3 s^2 (constraints.jerk_weight, the integral of the
// squared jerk of the plain accelerations) with both kinematics models. Per
// plan: D_MS, its change from the unweighted paper plan, the peak jerk between
// segments and its integral sum |j|^2 tau, the high-frequency curvature energy sum (d2 kappa)^2 over the
// stations, and the path / stated peak lateral acceleration (the continuous path
// the tracker follows against the plan's own peak). A Markdown table.
// Usage: hf_weight_study [TARGET_TIME=69]
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace calmride;

namespace {

struct Jerk {
  double peak = 0.0;      // m/s^3
  double integral = 0.0;  // m^2/s^5: sum |j|^2 tau, the jerk term without its weight
};
Jerk jerk_of(const planner::Plan& p) {
  Jerk j;
  for (std::size_t k = 0; k + 2 < p.rows.size(); ++k) {
    const planner::PlanRow &a = p.rows[k], &b = p.rows[k + 1];
    const double tau = 0.5 * (a.dt + b.dt), jerk = std::hypot(b.ax - a.ax, b.ay - a.ay) / tau;
    j.peak = std::max(j.peak, jerk);
    j.integral += jerk * jerk * tau;
  }
  return j;
}

double curvature_energy(const planner::Plan& p) {
  double sum = 0.0;
  for (std::size_t k = 1; k + 2 < p.rows.size(); ++k) {
    const double d2 = p.rows[k + 1].curvature - 2.0 * p.rows[k].curvature + p.rows[k - 1].curvature;
    sum += d2 * d2;
  }
  return sum;
}

}  // namespace

int main(int argc, char** argv) {
  const double target = argc > 1 ? std::atof(argv[1]) : 69.0;
  const scenarios::Route route(scenarios::load_scenario("a12-exit"));
  std::printf("a12-exit, MS, T = %.1f s (Ipopt)\n\n", target);
  std::printf(
      "| kinematics | jerk_weight (s^2) | D_MS | vs paper, 0 | peak jerk (m/s^3) | integral j^2 dt (m^2/s^5) | sum (d2 "
      "kappa)^2 (1/m^2) | path / stated peak a_y |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  double reference = 0.0;
  for (const planner::KinematicsModel model : {planner::KinematicsModel::paper, planner::KinematicsModel::continuous})
    for (const double w : {0.0, 0.003, 0.01, 0.03, 0.1, 0.3}) {
      planner::PlannerOptions o;
      o.objective = planner::Objective::ms;
      o.kinematics = model;
      o.jerk_weight = w;
      const planner::Plan plan = planner::plan_for_target_time(route, o, target, planner::IpoptSolver{});
      const tracking::PlannedLimits limits =
          tracking::check_planned_limits(plan, vehicle::VehicleParams{}, 0.95, &route);
      if (reference == 0.0) reference = plan.metrics.d_ms;
      const Jerk jerk = jerk_of(plan);
      std::printf("| %s | %g | %.1f | %+.1f %% | %.1f | %.0f | %.4f | %.2f / %.2f = %.3f |\n",
                  planner::to_string(model), w, plan.metrics.d_ms, 100.0 * (plan.metrics.d_ms / reference - 1.0),
                  jerk.peak, jerk.integral, curvature_energy(plan), limits.path_peak_lateral, limits.peak_lateral,
                  limits.path_peak_lateral / limits.peak_lateral);
    }
  return 0;
}
