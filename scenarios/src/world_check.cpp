// The world checks: one pass over a footprint's samples for road users and road,
// the goal and start on the track's own states.
#include "calmride/scenarios/world_check.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace calmride::scenarios {
namespace {

constexpr double kOutlineStep = 0.25;  // m between the footprint outline's points tested against the road

struct Sample {
  double t, x, y, heading, v;
};

// The track at its states and every sample_dt at most between them (heading the short way round).
std::vector<Sample> samples_of(const MotionTrack& tr, double sample_dt) {
  std::vector<Sample> out;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
    const double span = tr.t[i + 1] - tr.t[i];
    const int n = std::max(1, static_cast<int>(std::ceil(span / sample_dt - 1e-9)));
    const double turn = std::remainder(tr.heading[i + 1] - tr.heading[i], core::kTwoPi);
    for (int j = 0; j < n; ++j) {
      const double u = static_cast<double>(j) / n;
      out.push_back({tr.t[i] + u * span, tr.x[i] + u * (tr.x[i + 1] - tr.x[i]), tr.y[i] + u * (tr.y[i + 1] - tr.y[i]),
                     tr.heading[i] + u * turn, tr.v[i] + u * (tr.v[i + 1] - tr.v[i])});
    }
  }
  if (tr.size() > 0) out.push_back({tr.t.back(), tr.x.back(), tr.y.back(), tr.heading.back(), tr.v.back()});
  return out;
}

// The fastest the samples move (m/s): by their speeds or their positions, whichever is higher.
double top_speed(const std::vector<Sample>& samples) {
  double top = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    top = std::max(top, std::abs(samples[k].v));
    if (k > 0 && samples[k].t > samples[k - 1].t)
      top = std::max(top, std::hypot(samples[k].x - samples[k - 1].x, samples[k].y - samples[k - 1].y) /
                              (samples[k].t - samples[k - 1].t));
  }
  return top;
}

Shape footprint_at(const Footprint& box, const Sample& s) {
  return placed(rectangle(box.length, box.width, Eigen::Vector2d(box.centre_ahead, 0.0)), s.x, s.y, s.heading);
}

class UserCheck {
 public:
  // `ego_top_speed`: the track's highest speed (m/s), to bound how fast a gap can close.
  UserCheck(const World& w, const WorldCheckOptions& o, double ego_top_speed) : world_(w), options_(o) {
    for (const RoadUser& u : w.users) reach_.push_back(reach(u.shapes));
    cursor_.assign(w.users.size(), 0);
    wake_.assign(w.users.size(), -std::numeric_limits<double>::infinity());
    for (const RoadUser& u : w.users) {
      double top = 0.0;
      for (std::size_t k = 1; u.dynamic && k < u.states.size(); ++k)
        top = std::max(top, std::hypot(u.states[k].x - u.states[k - 1].x, u.states[k].y - u.states[k - 1].y) /
                                (u.states[k].t - u.states[k - 1].t));
      closing_bound_.push_back(top + ego_top_speed);
    }
  }

  // `front`: the ego footprint's front edge's centre; `screen`: also the time to collision and headway.
  void at(const Sample& s, const Shape& ego, const Eigen::Vector2d& front, const RoadLane* ego_lane, bool screen) {
    const Bounds ego_box = bounds(ego);
    const Eigen::Vector2d direction(std::cos(s.heading), std::sin(s.heading)), ego_v = s.v * direction;
    for (std::size_t i = 0; i < world_.users.size(); ++i) {
      if (!screen && s.t < wake_[i]) continue;  // too far to come nearer than the closest yet
      const RoadUser& u = world_.users[i];
      Eigen::Vector2d velocity;
      const std::optional<MovingBox::State> pose = u.at(s.t, cursor_[i], velocity);
      if (!pose) continue;
      const Eigen::Vector2d centre(pose->x, pose->y), apart_by = centre - ego_box.centre;
      const double within = reach_[i] + ego_box.radius, apart = apart_by.norm() - within;
      const Eigen::Vector2d closing = velocity - ego_v;  // the user's velocity relative to the ego's
      const bool near = !out_.min_distance || apart < *out_.min_distance;
      if (!near && closing_bound_[i] > 0.0) wake_[i] = s.t + (apart - *out_.min_distance) / closing_bound_[i];
      const bool may_meet = screen && passes_within(apart_by, closing, within);
      const bool leads = screen && ego_lane && s.v > 0.1 && velocity.dot(direction) >= 0.0 &&
                         (centre - front).dot(direction) > 0.0 && in_lane(centre, *ego_lane);
      if (!near && !may_meet && !leads) continue;
      std::vector<Shape> shapes;
      for (const Shape& shape : u.shapes) shapes.push_back(placed(shape, pose->x, pose->y, pose->heading));
      double gap = std::numeric_limits<double>::infinity();
      for (const Shape& shape : shapes) gap = std::min(gap, distance(ego, shape));
      if (!out_.min_distance || gap < *out_.min_distance) out_.min_distance = gap;
      if (gap == 0.0 && !out_.collision) out_.collision = Collision{u.id, s.t};
      if (may_meet) time_to_collision(u, shapes, ego, closing, s.t);
      if (leads && (!out_.min_headway || gap / s.v < *out_.min_headway))
        out_.min_headway = gap / s.v, out_.min_headway_user = u.id;
    }
  }
  RoadUserFigures figures() const { return out_; }

 private:
  // Whether a point at `from` moving at `velocity` comes within `reach` of the origin within the horizon.
  bool passes_within(const Eigen::Vector2d& from, const Eigen::Vector2d& velocity, double reach) const {
    const double speed2 = velocity.squaredNorm();
    const double tau = speed2 > 0.0 ? std::clamp(-from.dot(velocity) / speed2, 0.0, options_.ttc_horizon) : 0.0;
    return (from + tau * velocity).norm() <= reach;
  }
  void time_to_collision(const RoadUser& u, const std::vector<Shape>& shapes, const Shape& ego,
                         const Eigen::Vector2d& closing, double t) {
    for (const Shape& shape : shapes)
      if (const std::optional<double> ttc = time_to_contact(ego, shape, closing, options_.ttc_horizon))
        if (!out_.min_ttc || *ttc < *out_.min_ttc) out_.min_ttc = *ttc, out_.min_ttc_user = u.id, out_.min_ttc_at = t;
  }
  static bool in_lane(const Eigen::Vector2d& p, const RoadLane& lane) {
    return (lane.box.centre - p).norm() <= lane.box.radius && contains(lane.outline, p);
  }

  const World& world_;
  const WorldCheckOptions& options_;
  std::vector<double> reach_;
  std::vector<std::size_t> cursor_;    // each road user's state segment at the last sample
  std::vector<double> closing_bound_;  // m/s, the fastest its gap to the ego can close
  std::vector<double> wake_;           // s: before this it cannot come nearer than the closest so far
  RoadUserFigures out_;
};

// Whether every point of the footprint's outline lies on some lane (the one under its centre tried first).
bool on_road(const World& w, const Shape& ego, const RoadLane* under, double tolerance) {
  const Bounds box = bounds(ego);
  std::vector<const RoadLane*> near;
  if (under) near.push_back(under);
  for (const RoadLane& l : w.lanes)
    if (&l != under && (l.box.centre - box.centre).norm() <= l.box.radius + box.radius + tolerance) near.push_back(&l);
  const std::vector<Eigen::Vector2d>& c = ego.vertices;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d a = c[i], b = c[(i + 1) % c.size()];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kOutlineStep)));
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(j) / n);
      if (std::none_of(near.begin(), near.end(), [&](const RoadLane* l) { return contains(l->outline, p, tolerance); }))
        return false;
    }
  }
  return true;
}

bool linked(const RoadLane& from, const RoadLane& to) {
  const auto has = [&](const std::vector<std::string>& ids) {
    return std::find(ids.begin(), ids.end(), to.id) != ids.end();
  };
  return has(from.successors) || has(from.predecessors);
}

void follow_lanes(RoadFigures& r, const RoadLane* now, const RoadLane*& previous) {
  if (!now || now == previous) return;
  if (previous && !linked(*previous, *now)) ++r.lane_changes;
  if (std::find(r.lanes.begin(), r.lanes.end(), now->id) == r.lanes.end()) r.lanes.push_back(now->id);
  previous = now;
}

void note_direction(RoadFigures& r, const RoadLane* lane, const Sample& s) {
  if (!lane || std::abs(std::remainder(lane->direction_near({s.x, s.y}) - s.heading, core::kTwoPi)) <= core::kPi / 2)
    return;
  if (std::find(r.against.begin(), r.against.end(), lane->id) == r.against.end()) r.against.push_back(lane->id);
}

bool in_angle(const Range& r, double angle) {
  const double shifted = r.low + std::fmod(std::fmod(angle - r.low, core::kTwoPi) + core::kTwoPi, core::kTwoPi);
  return shifted <= r.high + 1e-12;
}

// Which conditions of `g` the state meets: position, time step, orientation, velocity.
std::array<bool, 4> meets(const World& w, const GoalState& g, const MotionTrack& tr, std::size_t i) {
  const Eigen::Vector2d p(tr.x[i], tr.y[i]);
  bool position = g.shapes.empty() && g.lanelets.empty();
  for (const Shape& s : g.shapes) position = position || contains(s, p);
  for (const std::string& id : g.lanelets)
    if (const RoadLane* l = w.find_lane(id)) position = position || contains(l->outline, p);
  const double step = std::round(tr.t[i] / w.time_step);
  return {position, !g.time_step || g.time_step->contains(step),
          !g.orientation || in_angle(*g.orientation, tr.heading[i]), !g.velocity || g.velocity->contains(tr.v[i])};
}

std::string range_text(const Range& r, const std::string& unit) {
  return r.low == r.high ? number_text(r.low) + unit
                         : "[" + number_text(r.low) + ", " + number_text(r.high) + "]" + unit;
}

std::vector<std::string> failed_conditions(const GoalState& g, const std::array<bool, 4>& ever, const MotionTrack& tr,
                                           double dt) {
  std::vector<std::string> out;
  if (!ever[0]) {
    std::string where;
    for (const std::string& id : g.lanelets) where += (where.empty() ? "lanelet " : ", ") + id;
    if (!g.shapes.empty()) where += (where.empty() ? "" : " or ") + std::string("its shapes");
    out.push_back("position: never in " + where);
  }
  if (!ever[1])
    out.push_back("time step " + range_text(*g.time_step, "") + ": the motion covers steps " +
                  number_text(std::round(tr.t.front() / dt)) + " to " + number_text(std::round(tr.t.back() / dt)));
  if (!ever[2]) out.push_back("orientation " + range_text(*g.orientation, " rad") + ": never");
  if (!ever[3]) out.push_back("velocity " + range_text(*g.velocity, " m/s") + ": never");
  if (out.empty()) out.push_back("each condition is met at some state, never all at one");
  return out;
}

}  // namespace

const RoadLane* lane_at(const World& world, const Eigen::Vector2d& p, double heading, const RoadLane* previous) {
  if (previous && contains(previous->outline, p)) return previous;
  const RoadLane* best = nullptr;
  double best_turn = std::numeric_limits<double>::infinity();
  for (const RoadLane& l : world.lanes)
    if ((l.box.centre - p).norm() <= l.box.radius && contains(l.outline, p)) {
      const double turn = std::abs(std::remainder(l.direction_near(p) - heading, core::kTwoPi));
      if (turn < best_turn) best_turn = turn, best = &l;
    }
  return best;
}

MotionFigures check_motion(const World& world, const MotionTrack& track, const Footprint& box,
                           const WorldCheckOptions& options) {
  MotionFigures out;
  const std::vector<Sample> samples = samples_of(track, options.sample_dt);
  UserCheck users(world, options, top_speed(samples));
  const RoadLane* lane = nullptr;
  double next_screen = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Sample& s = samples[k];
    const Shape ego = footprint_at(box, s);
    const Eigen::Vector2d centre = bounds(ego).centre;
    const RoadLane* now = lane_at(world, centre, s.heading, lane);
    follow_lanes(out.road, now, lane);
    note_direction(out.road, now, s);
    if (!world.lanes.empty() && !on_road(world, ego, now, options.road_tolerance)) {
      if (!out.road.first_outside) out.road.first_outside = s.t;
      if (k > 0) out.road.outside_s += s.t - samples[k - 1].t;
    }
    const Eigen::Vector2d front = centre + 0.5 * box.length * Eigen::Vector2d(std::cos(s.heading), std::sin(s.heading));
    const bool screen = s.t >= next_screen - 1e-9 || k + 1 == samples.size();
    if (screen) next_screen = s.t + options.screening_dt;
    users.at(s, ego, front, now, screen);
  }
  out.users = users.figures();
  if (!world.goal.empty()) out.goal = check_goal(world, world.goal, track);
  return out;
}

GoalFigures check_goal(const World& world, const std::vector<GoalState>& goal, const MotionTrack& track) {
  GoalFigures out;
  for (std::size_t i = 0; i < track.size() && !out.reached; ++i)
    for (const GoalState& g : goal) {
      const std::array<bool, 4> m = meets(world, g, track, i);
      if (m[0] && m[1] && m[2] && m[3]) out.reached = true, out.t = track.t[i];
    }
  if (out.reached) return out;
  for (std::size_t j = 0; j < goal.size(); ++j) {
    std::array<bool, 4> ever{false, false, false, false};
    for (std::size_t i = 0; i < track.size(); ++i) {
      const std::array<bool, 4> m = meets(world, goal[j], track, i);
      for (int c = 0; c < 4; ++c) ever[c] = ever[c] || m[c];
    }
    for (const std::string& f : failed_conditions(goal[j], ever, track, world.time_step))
      out.failed.push_back(goal.size() > 1 ? "goal state " + std::to_string(j) + ": " + f : f);
  }
  return out;
}

StartFigures check_start(const World& world, const StartState& start, const MotionTrack& track) {
  StartFigures out;
  const double dx = std::abs(track.x.front() - start.position.x()), dy = std::abs(track.y.front() - start.position.y());
  out.position_error = std::hypot(dx, dy);
  out.orientation_error = std::abs(std::remainder(track.heading.front() - start.orientation, core::kTwoPi));
  out.velocity_error = std::abs(track.v.front() - start.velocity);
  out.time_step_error = static_cast<int>(std::lround(track.t.front() / world.time_step)) - start.time_step;
  if (dx > 0.1 || dy > 0.1)
    out.failed.push_back("position " + number_text(out.position_error) + " m from " + start.element +
                         " (tolerance 0.1 m in x and y)");
  if (out.orientation_error > 0.1)
    out.failed.push_back("orientation " + number_text(out.orientation_error) + " rad off (tolerance 0.1 rad)");
  if (out.velocity_error > 2.0)
    out.failed.push_back("velocity " + number_text(out.velocity_error) + " m/s off (tolerance 2 m/s)");
  if (out.time_step_error != 0)
    out.failed.push_back("time step " + std::to_string(start.time_step + out.time_step_error) + ", not " +
                         std::to_string(start.time_step));
  out.matches = out.failed.empty();
  return out;
}

}  // namespace calmride::scenarios
