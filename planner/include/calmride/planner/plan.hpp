#pragma once
// A Plan: the planned motion as one row per station, its comfort metrics and
// the solver's report. This value object is what later stages consume.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/problem.hpp"

#include "calmride/core/enum_names.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace calmride::planner {

// Row k describes station k and the segment from it to station k + 1; the
// segment columns (ax, ay, ax_w, ay_w, curvature, dt) of the last row are 0.
// ax_w, ay_w are the band-pass outputs at the end of the segment.
struct PlanRow {
  int k = 0;
  double s = 0, t = 0, x = 0, y = 0, heading = 0, offset = 0, v = 0;
  double ax = 0, ay = 0, ax_w = 0, ay_w = 0, curvature = 0, dt = 0;
};

struct SolverReport {
  bool success = false;
  std::string status, message;
  int iterations = 0;         // of the final solve
  double solve_time_s = 0.0;  // all solves that produced this plan
  double objective = 0.0;     // J = D + W T of the final solve
  int solves = 1;             // > 1 for a --target-time search
  std::string name;           // the solver of the final solve: "ipopt", "calmride", "calmride>ipopt" (fell back)
};

// What made a plan (summary.json's "mode"): the integral planner, the receding
// horizon, a drive with the planner in the loop, an external planner.
enum class PlanOrigin { integral, rh, drive, external };
inline constexpr std::array<core::EnumName<PlanOrigin>, 4> plan_origin_names{{{"integral", PlanOrigin::integral},
                                                                              {"rh", PlanOrigin::rh},
                                                                              {"drive", PlanOrigin::drive},
                                                                              {"external", PlanOrigin::external}}};
const char* to_string(PlanOrigin origin);

// Receding-horizon statistics (mode "rh").
struct RecedingReport {
  double preview_time = 0.0, sampling_time = 0.0;  // Tp, Ts, s
  int horizon = 0;                                 // Np
  int steps = 0, fallbacks = 0;                    // fallbacks: steps that kept the previous plan
  std::vector<int> fallback_steps;
  int solver_fallbacks = 0;  // steps calmride's solver handed to Ipopt (--solver calmride)
  bool warm_start = true;
  double step_ms_median = 0, step_ms_p90 = 0, step_ms_p99 = 0, step_ms_max = 0;  // solve time per step
  int iterations_total = 0;
  double realtime_margin() const { return step_ms_p99 > 0.0 ? sampling_time * 1000.0 / step_ms_p99 : 0.0; }
};

struct Plan {
  std::string scenario;
  std::string scenario_source;  // built-in name or absolute path, to reload the route
  // A trajectory judged in a scenario's world (track --trajectory): that scenario, to draw
  // its road, road users and goal, and the world time (s) of the plan's t = 0; "" without.
  std::string world_source;
  double world_t0 = 0.0;
  // What a reader should know that does not stop the plan (a car that cannot drive it, a target
  // time at the road's limit): summary.json's "warnings" when any.
  std::vector<std::string> warnings;
  Objective objective = Objective::ms;
  // How the rows' a_y, heading and curvature follow from the waypoints; a
  // continuous plan's path is the G2 curve through them (tracking follows it).
  KinematicsModel kinematics = KinematicsModel::paper;
  double jerk_weight = 0.0;  // s^2, of the jerk term in its objective (0: none)
  PlanOrigin mode = PlanOrigin::integral;
  double weight = 0.0;
  std::optional<double> target_time;  // s, when the weight was searched for
  std::vector<PlanRow> rows;
  ComfortMetrics metrics;  // evaluated on the rows' accelerations (tail included)
  SolverReport solver;
  std::optional<RecedingReport> receding;

  double travel_time() const { return metrics.travel_time; }
  AccelerationSeries series() const;  // the rows' segments
};

}  // namespace calmride::planner
