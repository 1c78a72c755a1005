#pragma once
// The receding-horizon planner (the paper's Section II.D): at each step the NLP
// covers a preview distance D_p = v Tp ahead of the current waypoint, split
// into Np equal intervals; the first step of the solution is executed and the
// problem is solved again from there, until the route end.
#include "calmride/planner/integral.hpp"

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace calmride::planner {

struct RecedingOptions {
  double preview_time = 5.0;  // Tp, s
  int horizon = 25;           // Np intervals; nominal sampling time Ts = Tp / Np
  bool warm_start = true;     // start each step from the previous plan shifted by one step
  SolverOptions step_solver = [] {
    SolverOptions s;
    s.max_iterations = 200;
    s.tolerance = 1e-6;
    s.max_cpu_time = 2.0;  // s per step
    s.warm_start = true;   // every step starts near its solution: short horizon, nominal or shifted plan
    return s;
  }();

  double sampling_time() const { return preview_time / horizon; }
};

// Checks Tp > 0, Np >= 2 and solver limits; InputError names `source` and the field.
void validate(const RecedingOptions& options, const std::string& source);
// From Tp and Ts: Np = Tp / Ts must be a whole number (within 1e-6); InputError
// names `source` and the field ("tp" or "ts").
RecedingOptions receding_options_from(double preview_time, double sampling_time,
                                      const std::string& source = "plan request");

// What is known at the start of a step: the executed motion so far.
struct HorizonStart {
  double s = 0.0;                                            // m, station of the current waypoint
  double offset = 0.0;                                       // m
  double speed = 0.0;                                        // m/s
  Eigen::Vector2d previous_point = Eigen::Vector2d::Zero();  // the waypoint executed before the current one
  // 1/m, + left: the path's curvature at the current waypoint; continuous
  // kinematics starts the horizon's path with it (previous_point on its circle).
  double curvature = 0.0;
  FilterStates states;  // band-pass states at the current waypoint
};

// The horizon's stations from `start`: spacing v Tp / Np, shrunk to end exactly at
// the route end when it comes into view (then the final speed, if any, is fixed).
std::vector<double> horizon_stations(const scenarios::Route& route, const HorizonStart& start,
                                     const RecedingOptions& rh);
ProblemSetup horizon_setup(const scenarios::Route& route, const HorizonStart& start, const PlannerOptions& options,
                           const RecedingOptions& rh);
HorizonStart route_start(const scenarios::Route& route, KinematicsModel model);  // the integral problem's start

// Raised when a step fails and no earlier plan is left to fall back on.
class PlanningError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One run to the route end at options.weight. The plan's rows are the executed
// waypoints; plan.receding holds the step statistics.
Plan plan_receding(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                   const NlpSolver& solver);

// The planner in the loop (`calmride drive`): each step's first interval is
// driven by a car instead of executed exactly, and the next step starts where
// the car is. `execute` gets the step's horizon as a plan (absolute times from
// t), drives it until t_next (to its end when `last`: the horizon reaches the
// route end) and reports the car's estimated state there, with the mean
// accelerations it measured over the interval (which advance the band-pass
// states, as the planner's exact ZOH step does for a planned interval).
struct ExecutedInterval {
  HorizonStart reached;       // s, offset, speed, previous_point (the car's position at t); states are filled in
  double ax = 0.0, ay = 0.0;  // m/s^2, measured means over [t, t_next]
  bool stopped = false;       // the car could not go on (left the road, spun, ...): the drive ends
};
using IntervalExecutor = std::function<ExecutedInterval(const Plan& horizon, double t, double t_next, bool last)>;

// One re-plan of a drive (replans.csv).
struct ReplanRecord {
  double t = 0.0;           // s
  double latency_ms = 0.0;  // the solve's wall time
  std::string status;
  bool fallback = false, deadline_miss = false;  // the previous plan went on; the solve took longer than the deadline
  std::string reason;                            // why the previous plan went on (empty when the new one is followed)
  double s = 0.0;                                // m, the start station (the car's, projected)
  double offset = 0.0, speed = 0.0;              // the plan's first station after the start: m, m/s
  // Change at that station between the new plan and the previous one (0 for the first): m, m/s.
  double jump_offset = 0.0, jump_speed = 0.0;
};

struct LoopOptions {
  double deadline_ms = 0.0;  // a solve slower than this counts as missed and its plan is not used; 0: Ts
  // The route as the planner knows it when the car is at station s (m): speed
  // limits it learns of late; the same geometry as `route`. Empty: `route`.
  std::function<const scenarios::Route&(double s)> route_at;
};

// The drive to the route end (or the car's stop); the plan's rows are the
// executed waypoints (the car's states at each re-plan, then the last horizon).
Plan plan_receding_in_loop(const scenarios::Route& route, const PlannerOptions& options, const RecedingOptions& rh,
                           const NlpSolver& solver, const IntervalExecutor& execute, const LoopOptions& loop,
                           std::vector<ReplanRecord>& replans);

// Whole runs with W searched so the executed travel time meets the target.
Plan plan_receding_for_target_time(const scenarios::Route& route, const PlannerOptions& options,
                                   const RecedingOptions& rh, double target_time, const NlpSolver& solver,
                                   const std::function<void(const std::string&)>& progress = {},
                                   const std::string& source = "plan request");

// How a route is planned: one NLP over it (integral) or receding horizon (rh).
enum class PlanMode { integral, rh };
inline constexpr std::array<core::EnumName<PlanMode>, 2> plan_mode_names{
    {{"integral", PlanMode::integral}, {"rh", PlanMode::rh}}};

// One entry point for both modes: integral or receding horizon ("rh"), at a
// weight or a target travel time (then `options.weight` is the search's start).
struct PlanRequest {
  PlanMode mode = PlanMode::integral;
  double preview_time = 5.0, sampling_time = 0.2;  // rh: Tp, Ts (Np = Tp / Ts)
  bool warm_start = true;                          // rh
  std::optional<double> target_time;               // s
  std::string source = "plan request";             // names the request in messages
};
Plan plan_route(const scenarios::Route& route, const PlannerOptions& options, const PlanRequest& request,
                const NlpSolver& solver, const std::function<void(const std::string&)>& progress = {});

}  // namespace calmride::planner
