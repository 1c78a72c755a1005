#pragma once
// CommonRoad scenarios (formats 2018b and 2020a, docs/SCENARIOS.md): the lanelet
// network, planning problems and obstacles as read, and the route along a chain
// of lanelets as a Scenario; the whole file as a World for the world checks.
// Obstacles are drawn and checked against, never simulated or planned around.
#include "calmride/scenarios/scenario.hpp"
#include "calmride/scenarios/world.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace calmride::scenarios::commonroad {

struct Lanelet {
  std::string id;
  std::vector<Eigen::Vector2d> left, right;  // bounds, point i of one beside point i of the other
  std::vector<std::string> successors, predecessors;
  std::string adjacent_left, adjacent_right;  // ids, "" when none
  bool left_same_direction = true, right_same_direction = true;
  std::vector<std::string> types;  // laneletType entries (2020a), e.g. "urban", "highway"
  std::optional<double> v_max;     // m/s: <speedLimit> (2018b) or the lowest max-speed sign referenced
  // The centre line: the midpoints of the bound points, as the format defines it.
  std::vector<Eigen::Vector2d> centre() const;
  double length() const;  // m, of the centre line
};

struct PlanningProblem {
  std::string id;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // m (a shape's centre when the state gives a shape)
  double orientation = 0.0;                            // rad
  double velocity = 0.0;                               // m/s
  int time_step = 0;
  std::vector<std::string> goal_lanelets;         // lanelets named by the goal states' positions
  std::vector<Eigen::Vector2d> goal_points;       // centres of the goal states' shapes
  std::optional<Range> goal_time, goal_velocity;  // steps, m/s (first goal state)
  std::vector<GoalState> goals;                   // every goal state, whole
};

// An obstacle as recorded: a box moving through its states (static: one state).
struct Obstacle {
  std::string id, type;
  bool dynamic = false;
  double length = 0.0, width = 0.0;  // m, of its rectangle (else of the box around its shapes), for drawing
  std::vector<Shape> shapes;         // in its own frame (x along its orientation)
  struct State {
    int time_step = 0;
    double x = 0.0, y = 0.0, orientation = 0.0;  // m, rad
  };
  std::vector<State> states;  // by time step
};

struct Document {
  std::string source, version, benchmark_id;
  double time_step = 0.1;  // s, timeStepSize
  std::vector<Lanelet> lanelets;
  std::vector<PlanningProblem> problems;
  std::vector<Obstacle> obstacles;
  std::unordered_map<std::string, std::size_t> lanelet_index;
  const Lanelet* find(const std::string& id) const;
};

// Parses a CommonRoad XML document; InputError naming `source`, the element
// (lanelet[id=7]/leftBound) and the value for anything malformed.
Document parse_document(const std::string& xml, const std::string& source);
Document read_document(const std::string& path);

// What `calmride scenarios --file` prints: lanelets (id, length, successors,
// type, speed limit) and planning problems (id, initial state, goal).
std::string describe(const Document& document);

// The route `selection` names (lanelets, else a planning problem, the first
// by default): centre line, widths, speed limits, start state, lanelets and
// obstacles for drawing. InputError naming the lanelet or problem.
Scenario import_route(const Document& document, const RoadSelection& selection);

// The file's world: every lanelet as a road lane (its limit, or the route's default), every
// obstacle as a road user (times: step x time step), and `problem`'s start and goal (the
// first problem by default; none when the file has none). InputError naming an unknown problem.
World world_of(const Document& document, const std::optional<std::string>& problem);

}  // namespace calmride::scenarios::commonroad
