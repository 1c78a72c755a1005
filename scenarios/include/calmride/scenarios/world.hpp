#pragma once
// What a scenario file holds besides a route (docs/VALIDATION.md): the road as its
// lanes' outlines, the road users and their recorded motion, and the planning
// problem's start and goal. A value for the world checks (world_check.hpp); read from
// CommonRoad (commonroad.hpp: world_of) or an OpenDRIVE route's roads (load_world).
#include "calmride/scenarios/scenario.hpp"
#include "calmride/scenarios/shapes.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace calmride::scenarios {

// An initial state or goal value: exact, or an interval.
struct Range {
  double low = 0.0, high = 0.0;
  double mid() const { return 0.5 * (low + high); }
  bool contains(double v) const { return v >= low && v <= high; }
};

// A lane of the road: its outline (left bound, then the right bound backwards), links and limit.
struct RoadLane {
  std::string id;
  std::vector<Eigen::Vector2d> left, right;  // bounds in the driving direction, point i beside point i
  std::vector<std::string> successors, predecessors;
  double v_max = 0.0;  // m/s, its speed limit (the format's default where it gives none)
  Shape outline;
  Bounds box;
  // The driving direction (rad) at the centre segment nearest `p`.
  double direction_near(const Eigen::Vector2d& p) const;
};
// A lane's outline (its left bound, then its right bound backwards) and its driving direction
// (rad) at the centre segment nearest p: one rule for road lanes and CommonRoad lanelets.
Shape lane_outline(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right);
double lane_direction_near(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right,
                           const Eigen::Vector2d& p);
RoadLane road_lane(std::string id, std::vector<Eigen::Vector2d> left, std::vector<Eigen::Vector2d> right, double v_max);

// Another road user as recorded: its shapes in its own frame (x forward), moved through its states.
struct RoadUser {
  std::string id, type;
  bool dynamic = false;
  std::vector<Shape> shapes;
  std::vector<MovingBox::State> states;  // t: s, from the scenario's time 0
  // Where it is at t: a static one always at its state; a dynamic one between its states
  // (as render draws it) and nowhere before the first or after the last (as CommonRoad has it).
  std::optional<MovingBox::State> at(double t) const;
  // The same with a cursor (MovingBox::between); `velocity`: the recorded segment's (m/s; 0 when static).
  std::optional<MovingBox::State> at(double t, std::size_t& segment, Eigen::Vector2d& velocity) const;
};

struct StartState {
  std::string element;  // planningProblem[id=N]/initialState, for messages
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double orientation = 0.0, velocity = 0.0;  // rad, m/s
  int time_step = 0;
};

// One goal state: reached by a state that meets every condition given (CommonRoad).
struct GoalState {
  std::vector<Shape> shapes;                              // position: inside one of these (world frame) ...
  std::vector<std::string> lanelets;                      // ... or in one of these lanes
  std::optional<Range> time_step, orientation, velocity;  // steps, rad, m/s
};

struct World {
  std::string source;
  std::string benchmark_id;  // the file's (CommonRoad benchmarkID); "" where it names none
  double time_step = 0.1;    // s per recorded step (0: none recorded)
  std::vector<RoadLane> lanes;
  std::vector<RoadUser> users;
  std::string problem;  // the planning problem's id ("" without one)
  std::optional<StartState> start;
  std::vector<GoalState> goal;  // any of them (empty: none given)
  const RoadLane* find_lane(const std::string& id) const;
};

// The world of a road file (CommonRoad: its lanelets, obstacles and the selection's planning
// problem; OpenDRIVE: the driving lanes of the route's roads, both directions); nullopt
// for routes without one (JSON scenarios, built-ins, lane CSVs).
std::optional<World> load_world(const ScenarioRef& ref);

}  // namespace calmride::scenarios
