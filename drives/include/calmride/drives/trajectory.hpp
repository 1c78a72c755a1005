#pragma once
// Trajectories recorded from other planners (docs/TRAJECTORIES.md): a CSV of
// t, x, y (and optional v, heading, ax, ay), projected on a route's lane centre
// and put on its stations as a plan, to be tracked and judged like calmride's own.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/world_check.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace calmride::drives {

struct Trajectory {
  std::string source;            // the file, for messages
  std::vector<int> lines;        // the file's line of each point
  std::vector<double> t, x, y;   // s; m in the road's frame
  std::vector<double> v;         // m/s: the file's, or from the positions and times
  bool speeds_given = false;     // the file has a v column
  std::vector<double> heading;   // rad, the file's (empty without a heading column)
  std::vector<double> ax, ay;    // m/s^2, longitudinal and lateral, the file's (empty without the columns)
  std::string element;           // a solution's state elements ("ksTrajectory[planningProblem=1]/ksState"); "" for CSVs
  std::string planning_problem;  // a solution's: the problem its trajectory solves
  std::string benchmark_id;      // a solution's ("KS2:SM1:DEU_Guetersloh-36_1_T-1:2020a"); "" for CSVs
};

// The vehicle parameter set a benchmark id names (its first field's digit: KS2 -> 2), if any.
std::optional<int> vehicle_set(const std::string& benchmark_id);
// The benchmark's vehicle rectangle of parameter set 1 (Ford Escort, 4.298 x 1.674 m), 2 (BMW 320i,
// 4.508 x 1.610 m) or 3 (VW Vanagon, 4.569 x 1.844 m), centred at a state's position (CommonRoad's
// vehicle models); InputError naming `source` for another set.
scenarios::Footprint benchmark_footprint(int set, const std::string& source);
// The trajectory's states (world times: t + offset s) with headings from the file, else along its path.
scenarios::MotionTrack motion_track(const Trajectory& trajectory);

// The checks every trajectory passes, whatever its format (InputError naming the point):
// at least 2 points, times increasing, no point farther than 100 m from the one before,
// speeds (when given) within [0, 100] m/s.
void check_trajectory(const Trajectory& trajectory);

// Reads the CSV (header t,x,y required; v, heading and ax, ay (both or neither)
// optional; other columns ignored). InputError naming the file, row and column: fewer than 2 rows, a value
// that is not a finite number, times not increasing, a point farther than 100 m
// from the one before, a negative speed. Without v, each point's speed is the
// path length between its neighbours over their time difference.
Trajectory read_trajectory_csv(const std::filesystem::path& path);

// Reads a CommonRoad solution (<CommonRoadSolution>): the trajectory of
// `planning_problem` (default: the first), pm, ks, st, std or mb states; t = time
// step x `time_step` (s); v from the states (pm: |xVelocity, yVelocity|; mb: with
// yVelocity); heading = orientation (pm: from the velocity). The same checks as the CSV's,
// naming the state's element.
Trajectory read_commonroad_solution(const std::filesystem::path& path, double time_step,
                                    const std::optional<std::string>& planning_problem = std::nullopt);
// A solution (by its root element) or a CSV. A solution needs `time_step`; InputError naming
// --time-step without.
Trajectory read_trajectory(const std::filesystem::path& path, std::optional<double> time_step,
                           const std::optional<std::string>& planning_problem = std::nullopt);

// What projecting a trajectory on a route found, for the report.
struct TrajectoryCheck {
  double s_first = 0.0, s_last = 0.0;  // m, the span of the route the trajectory covers
  double max_offset = 0.0;             // m, the largest |offset| from the lane centre
  int outside_bounds = 0;              // stations beyond the lateral bounds
  int above_speed_limit = 0;           // stations above v_max
  double max_over_speed = 0.0;         // m/s beyond v_max at worst
  double max_time_disagreement = 0.0;  // s, the file's times against the plan's (from its path and speeds)
  // With ax, ay in the file: its accelerations against those of its path and speeds (the plan's), m/s^2.
  std::optional<double> acceleration_rms_disagreement, acceleration_max_disagreement;
  double acceleration_max_at = 0.0;  // s, the plan's time there
};

struct TrajectoryPlan {
  planner::Plan plan;
  TrajectoryCheck check;
};

// The trajectory on the route's stations within the span it covers (offset and
// speed interpolated linearly in s between its points): kinematics and comfort
// from that path and those speeds (planner::assemble_plan, paper kinematics).
// InputError naming the row: a point beyond `max_lateral` of the lane centre, or
// one that goes back along the route; a span shorter than two stations.
TrajectoryPlan trajectory_plan(const Trajectory& trajectory, const scenarios::Route& route,
                               const planner::ComfortSettings& comfort);

// Stations, offsets, bounds, speed limits and times, for people; and as DIR/trajectory.json.
std::string brief_report(const TrajectoryCheck& check, const Trajectory& trajectory);
nlohmann::json to_json(const TrajectoryCheck& check, const Trajectory& trajectory);

}  // namespace calmride::drives
