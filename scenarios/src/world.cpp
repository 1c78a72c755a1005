// The world of a scenario file: road lanes as outlines, road users through their states.
#include "calmride/scenarios/world.hpp"

#include "calmride/core/input_file.hpp"
#include "calmride/scenarios/commonroad.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::scenarios {

double RoadLane::direction_near(const Eigen::Vector2d& p) const { return lane_direction_near(left, right, p); }

Shape lane_outline(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right) {
  Shape outline{left, 0.0};
  outline.vertices.insert(outline.vertices.end(), right.rbegin(), right.rend());
  return outline;
}

double lane_direction_near(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right,
                           const Eigen::Vector2d& p) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < left.size(); ++i) {
    const Eigen::Vector2d a = 0.5 * (left[i] + right[i]), d = 0.5 * (left[i + 1] + right[i + 1]) - a;
    const double u = d.squaredNorm() > 0.0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    if (const double dist = (a + u * d - p).norm(); dist < best_d) best_d = dist, best = i;
  }
  const Eigen::Vector2d d = 0.5 * (left[best + 1] + right[best + 1]) - 0.5 * (left[best] + right[best]);
  return std::atan2(d.y(), d.x());
}

RoadLane road_lane(std::string id, std::vector<Eigen::Vector2d> left, std::vector<Eigen::Vector2d> right,
                   double v_max) {
  RoadLane lane;
  lane.id = std::move(id);
  lane.outline = lane_outline(left, right);
  lane.box = bounds(lane.outline);
  lane.left = std::move(left), lane.right = std::move(right);
  lane.v_max = v_max;
  return lane;
}

std::optional<MovingBox::State> RoadUser::at(double t) const {
  if (!dynamic) return states.front();
  return MovingBox::between(states, t);
}

std::optional<MovingBox::State> RoadUser::at(double t, std::size_t& segment, Eigen::Vector2d& velocity) const {
  velocity = Eigen::Vector2d::Zero();
  if (!dynamic) return states.front();
  const std::optional<MovingBox::State> s = MovingBox::between(states, t, segment);
  if (s && segment + 1 < states.size()) {
    const MovingBox::State &a = states[segment], &b = states[segment + 1];
    velocity = Eigen::Vector2d(b.x - a.x, b.y - a.y) / (b.t - a.t);
  }
  return s;
}

const RoadLane* World::find_lane(const std::string& id) const {
  for (const RoadLane& l : lanes)
    if (l.id == id) return &l;
  return nullptr;
}

namespace {

constexpr double kLinkGap = 0.5;  // m between a lane's end and the start of the lane it leads into

// The driving lanes a route's roads draw, in their driving direction, linked where one ends
// at another's start: an OpenDRIVE route's world (no road users, no planning problem).
World world_of_lanes(const Scenario& s) {
  World w;
  w.source = s.source;
  w.time_step = 0.0;  // no recorded steps
  for (const LaneStrip& strip : s.lanes_drawn) {
    if (strip.type != "driving" || strip.left.size() < 2) continue;
    std::vector<Eigen::Vector2d> left, right;
    for (std::size_t i = 0; i < strip.left.size(); ++i)
      left.push_back(strip.left[i].head<2>()), right.push_back(strip.right[i].head<2>());
    if (!strip.along) {  // driven against the points' order: its left edge is their right
      std::swap(left, right);
      std::reverse(left.begin(), left.end()), std::reverse(right.begin(), right.end());
    }
    w.lanes.push_back(road_lane(strip.id, std::move(left), std::move(right), strip.v_max.value_or(s.v_max)));
  }
  const auto centre = [](const RoadLane& l, std::size_t i) { return 0.5 * (l.left[i] + l.right[i]); };
  for (RoadLane& a : w.lanes)
    for (RoadLane& b : w.lanes)
      if (&a != &b && (centre(a, a.left.size() - 1) - centre(b, 0)).norm() <= kLinkGap)
        a.successors.push_back(b.id), b.predecessors.push_back(a.id);
  return w;
}

}  // namespace

std::optional<World> load_world(const ScenarioRef& ref) {
  if (is_builtin(ref.name_or_path)) return std::nullopt;
  const std::string root = xml_root_element(ref.name_or_path);
  if (root == "commonRoad")
    return commonroad::world_of(commonroad::read_document(ref.name_or_path), ref.selection.planning_problem);
  if (root == "OpenDRIVE") return world_of_lanes(load_scenario(ref));
  return std::nullopt;
}

}  // namespace calmride::scenarios
