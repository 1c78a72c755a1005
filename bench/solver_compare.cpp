// calmride's interior-point solver against Ipopt on the same problems, in one run.
//   solver_compare integral [SCENARIO]   the integral problem, MS and MA at the
//       weights of docs/RESULTS.md: solve time of each solver (best of 7), the
//       ratio, and how far the plans differ.
//   solver_compare receding [SCENARIO] [TOL]   the 18 receding-horizon configurations
//       (Tp 3, 4, 5 s x Ts 0.1, 0.2, 0.5 s x MS, MA) at fixed W: per-step median
//       and p99 of each solver, the ratios, Ts/p99, fallbacks, and the plan differences;
//       TOL (default the planner's 1e-6) sets both solvers' step tolerance.
//   solver_compare scaling [KM ...]   the integral problem at W 5 on generated roads
//       (default 1, 4, 16 and 64 km; 2 m stations, 80 m lines between R 250 m arcs of
//       30 deg, alternately left and right, 60 km/h start, 80 km/h limit), MS and MA:
//       each solver's time (best of 3, one at 64 km), iterations, the ratio, and the
//       time per station and iteration.
//   solver_compare derivatives [SCENARIO]   one derivative pass (gradient, Jacobian,
//       Lagrangian Hessian) of the first receding-horizon step at Np = 50, MS and MA: mean ms.
// Plan differences: objective (relative), travel time (ms), max |offset| and |speed| differences.
// A leading --paper plans in the paper's formulation ("kinematics": "paper"; else the defaults).
#include "calmride/planner/integral.hpp"
#include "calmride/planner/interior_point.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/receding.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

using namespace calmride;
using namespace calmride::planner;

namespace {

struct Difference {
  double objective_rel = 0.0, time_ms = 0.0, offset = 0.0, speed = 0.0;
};

Difference compare(const Plan& a, const Plan& b) {
  Difference d;
  d.objective_rel = std::abs(a.solver.objective - b.solver.objective) / std::max(1e-12, std::abs(b.solver.objective));
  d.time_ms = 1000.0 * std::abs(a.travel_time() - b.travel_time());
  if (a.rows.size() != b.rows.size()) return {1e9, 1e9, 1e9, 1e9};
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    d.offset = std::max(d.offset, std::abs(a.rows[i].offset - b.rows[i].offset));
    d.speed = std::max(d.speed, std::abs(a.rows[i].v - b.rows[i].v));
  }
  return d;
}

}  // namespace

namespace {

using OptionsFor = std::function<PlannerOptions(Objective, double)>;
constexpr double kWeight[2] = {5.542, 10.317};  // MS 75 s and MA 69 s integral weights on a12-exit

// One derivative pass and one value pass of the first receding-horizon step at Np = 50.
void derivatives(const scenarios::Route& route, const OptionsFor& options_for) {
  const double* weight = kWeight;
  std::printf("| obj | Np | variables | values ms | derivatives ms |\n|---|---|---|---|---|\n");
  for (int o = 0; o < 2; ++o) {
    const PlannerOptions options = options_for(o == 0 ? Objective::ms : Objective::ma, weight[o]);
    const RecedingOptions rh = receding_options_from(5.0, 0.1);
    PlanningProblem problem(horizon_setup(route, route_start(route, options.kinematics), options, rh));
    const Eigen::VectorXd x = problem.initial_guess();
    Eigen::VectorXd grad(problem.num_variables()), g(problem.num_constraints()),
        lambda = Eigen::VectorXd::Ones(problem.num_constraints());
    std::vector<double> jac(problem.jacobian_structure().size()), hess(problem.hessian_structure().size());
    constexpr int kPasses = 2000;
    double sink = 0.0;
    auto time = [&](auto&& pass) {
      const auto start = std::chrono::steady_clock::now();
      for (int rep = 0; rep < kPasses; ++rep) {
        Eigen::VectorXd xr = x;
        xr(problem.v_index(1)) += 1e-9 * rep;  // a new point each pass
        problem.set_point(xr.data());
        pass();
      }
      return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() / kPasses;
    };
    const double values = time([&] {
      sink += problem.objective();
      problem.constraints(g.data());
    });
    const double derivs = time([&] {
      problem.gradient(grad.data());
      problem.jacobian(jac.data());
      problem.hessian(1.0, lambda.data(), hess.data());
      sink += hess[0];
    });
    std::printf("| %s | %d | %d | %.4f | %.4f |\n", to_string(options.objective), rh.horizon, problem.num_variables(),
                values, derivs);
    if (sink == 0.123) std::printf(" ");
  }
}

// The integral problem with both solvers, best of 7.
void integral(const scenarios::Route& route, const OptionsFor& options_for, const IpoptSolver& ipopt,
              const InteriorPointSolver& own) {
  const double* weight = kWeight;
  std::printf(
      "| obj | W | Ipopt s | calmride s | Ipopt / calmride | iterations (Ipopt, calmride) | objective rel diff | T "
      "diff ms | offset diff m | speed diff m/s |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n");
  for (int o = 0; o < 2; ++o) {
    PlannerOptions options = options_for(o == 0 ? Objective::ms : Objective::ma, weight[o]);
    if (std::getenv("CALMRIDE_SOLVER_LOG")) options.solver.print_level = 1;  // the iteration log on stderr
    Plan a, b;
    double ta = 1e9, tb = 1e9;
    for (int rep = 0; rep < 7; ++rep) {
      a = plan_integral(route, options, ipopt);
      b = plan_integral(route, options, own);
      ta = std::min(ta, a.solver.solve_time_s);
      tb = std::min(tb, b.solver.solve_time_s);
    }
    const Difference d = compare(b, a);
    std::printf("| %s | %.3f | %.4f | %.4f | %.1f | %d, %d | %.1e | %.3f | %.1e | %.1e |%s\n",
                to_string(options.objective), options.weight, ta, tb, ta / tb, a.solver.iterations, b.solver.iterations,
                d.objective_rel, d.time_ms, d.offset, d.speed,
                b.solver.success ? "" : (" calmride FAILED: " + b.solver.status + " " + b.solver.message).c_str());
    std::fflush(stdout);
  }
}

// A road of `km` kilometres: 80 m lines between R 250 m, 30 deg arcs, alternately left and right.
scenarios::Route generated_road(double km) {
  nlohmann::json segments = nlohmann::json::array();
  const double unit = 80.0 + 250.0 * std::acos(-1.0) / 6.0;
  const int units = static_cast<int>(std::ceil(km * 1000.0 / unit));
  for (int i = 0; i < units; ++i) {
    segments.push_back({{"type", "line"}, {"length", 80.0}});
    segments.push_back({{"type", "arc"}, {"radius", 250.0}, {"angle_deg", i % 2 == 0 ? 30.0 : -30.0}});
  }
  const nlohmann::json doc = {{"name", "generated-" + std::to_string(units) + "-units"},
                              {"start", {{"x", 0.0}, {"y", 0.0}, {"heading_deg", 0.0}}},
                              {"lane_width", 3.5},
                              {"station_spacing", 2.0},
                              {"speed_limit_kmh", 80.0},
                              {"initial_speed_kmh", 60.0},
                              {"segments", segments}};
  return scenarios::Route(scenarios::parse_scenario(doc, "generated road"));
}

// Solve time and iterations of the integral problem at W 5 on generated roads, both solvers.
void scaling(const std::vector<double>& lengths, const OptionsFor& options_for, const IpoptSolver& ipopt,
             const InteriorPointSolver& own) {
  std::printf(
      "| obj | km | stations | Ipopt s | calmride s | Ipopt / calmride | iterations (Ipopt, calmride) | calmride "
      "us per station and iteration | objective rel diff |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int o = 0; o < 2; ++o)
    for (double km : lengths) {
      const scenarios::Route route = generated_road(km);
      PlannerOptions options = options_for(o == 0 ? Objective::ms : Objective::ma, 5.0);
      if (std::getenv("CALMRIDE_SOLVER_LOG")) options.solver.print_level = 1;
      Plan a, b;
      double ta = 1e9, tb = 1e9;
      for (int rep = 0; rep < (km > 20.0 ? 1 : 3); ++rep) {
        a = plan_integral(route, options, ipopt);
        b = plan_integral(route, options, own);
        ta = std::min(ta, a.solver.solve_time_s);
        tb = std::min(tb, b.solver.solve_time_s);
      }
      const auto stations = route.stations().size();
      std::printf("| %s | %.0f | %zu | %.3f | %.3f | %.1f | %d, %d | %.2f | %.1e |%s\n", to_string(options.objective),
                  km, stations, ta, tb, ta / tb, a.solver.iterations, b.solver.iterations,
                  1e6 * tb / (static_cast<double>(stations) * std::max(1, b.solver.iterations)),
                  compare(b, a).objective_rel,
                  b.solver.success ? "" : (" calmride FAILED: " + b.solver.status + " " + b.solver.message).c_str());
      std::fflush(stdout);
    }
}

// The 18 receding-horizon configurations with both solvers; tolerance <= 0: the planner's.
void receding(const scenarios::Route& route, const OptionsFor& options_for, const IpoptSolver& ipopt,
              const InteriorPointSolver& own, double tolerance) {
  const double* weight = kWeight;
  std::printf(
      "| obj | Tp | Ts | steps | Ipopt median ms | Ipopt p99 ms | calmride median ms | calmride p99 ms | median ratio "
      "| p99 ratio | Ts/p99 | fallbacks (Ipopt, calmride) | objective rel diff | T diff ms | offset diff m | speed "
      "diff m/s |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int o = 0; o < 2; ++o)
    for (double tp : {3.0, 4.0, 5.0})
      for (double ts : {0.1, 0.2, 0.5}) {
        const PlannerOptions options = options_for(o == 0 ? Objective::ms : Objective::ma, weight[o]);
        RecedingOptions rh = receding_options_from(tp, ts);
        if (tolerance > 0.0) rh.step_solver.tolerance = tolerance;
        const Plan a = plan_receding(route, options, rh, ipopt);
        const Plan b = plan_receding(route, options, rh, own);
        const RecedingReport &ra = *a.receding, &rb = *b.receding;
        const Difference d = compare(b, a);
        std::printf(
            "| %s | %.0f | %.1f | %d | %.3f | %.3f | %.3f | %.3f | %.1f | %.1f | %.0f | %d, %d | %.1e | %.3f | %.1e | "
            "%.1e |\n",
            to_string(options.objective), tp, ts, rb.steps, ra.step_ms_median, ra.step_ms_p99, rb.step_ms_median,
            rb.step_ms_p99, ra.step_ms_median / rb.step_ms_median, ra.step_ms_p99 / rb.step_ms_p99,
            ts * 1000.0 / rb.step_ms_p99, ra.fallbacks, rb.fallbacks, d.objective_rel, d.time_ms, d.offset, d.speed);
        std::fflush(stdout);
      }
}

}  // namespace

int main(int argc, char** argv) {
  const bool paper = argc > 1 && std::strcmp(argv[1], "--paper") == 0;
  if (paper) --argc, ++argv;
  const OptionsFor options_for = [&](Objective objective, double w) {
    PlannerOptions o;
    o.objective = objective;
    o.weight = w;
    if (paper) o.kinematics = KinematicsModel::paper;
    return o;
  };
  const std::string command = argc > 1 ? argv[1] : "";
  const IpoptSolver ipopt;
  const InteriorPointSolver own;
  if (command == "scaling") {
    std::vector<double> lengths;
    for (int i = 2; i < argc; ++i) lengths.push_back(std::atof(argv[i]));
    if (lengths.empty()) lengths = {1.0, 4.0, 16.0, 64.0};
    scaling(lengths, options_for, ipopt, own);
    return 0;
  }
  const std::string name = argc > 2 ? argv[2] : scenarios::default_scenario_name;
  const scenarios::Route route(scenarios::load_scenario(name));
  if (command == "derivatives")
    derivatives(route, options_for);
  else if (command == "receding")
    receding(route, options_for, ipopt, own, argc > 3 ? std::atof(argv[3]) : 0.0);
  else
    integral(route, options_for, ipopt, own);
  return 0;
}
