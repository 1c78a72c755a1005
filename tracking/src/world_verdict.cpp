// The world checks in the verdict: what collides, leaves the road, misses the goal
// or starts elsewhere is a reason; a short time to collision and a lane driven the
// wrong way are warnings. Also their feasibility.json blocks.
#include "calmride/core/json_fields.hpp"
#include "calmride/tracking/feasibility.hpp"
#include "world_verdict.hpp"

#include <cmath>

namespace calmride::tracking {
namespace {

std::string hundredths(double x) { return number_text(std::round(x * 100.0) / 100.0); }

std::string joined(const std::vector<std::string>& parts, const std::string& separator) {
  std::string s;
  for (const std::string& p : parts) s += (s.empty() ? "" : separator) + p;
  return s;
}

scenarios::MotionTrack achieved_track(const SimLog& log, double t0) {
  scenarios::MotionTrack tr;
  for (const LogRow& row : log.rows) {
    tr.t.push_back(row.t + t0), tr.x.push_back(row.x), tr.y.push_back(row.y);
    tr.heading.push_back(row.heading), tr.v.push_back(row.v);
  }
  return tr;
}

// The reasons and warnings of one motion; `who` names it ("the planned footprint", "the car").
void judge_motion(FeasibilityReport& r, const scenarios::MotionFigures& m, const std::string& who,
                  const FeasibilityThresholds& th) {
  if (m.users.collision)
    r.reasons.push_back(who + " collides with road user " + m.users.collision->user +
                        " at t = " + hundredths(m.users.collision->t) + " s");
  if (m.road.outside_s > th.max_lane_departure || (m.road.first_outside && th.max_lane_departure == 0.0))
    r.reasons.push_back(who + " leaves the road for " + hundredths(m.road.outside_s) +
                        " s (first at t = " + hundredths(m.road.first_outside.value_or(0.0)) + " s)");
  if (m.goal && !m.goal->reached)
    r.reasons.push_back(who + " does not reach the goal: " + joined(m.goal->failed, "; "));
  if (m.users.min_ttc && *m.users.min_ttc < th.min_ttc && !m.users.collision)
    r.warnings.push_back(who + ": time to collision " + hundredths(*m.users.min_ttc) + " s with road user " +
                         m.users.min_ttc_user + " at t = " + hundredths(m.users.min_ttc_at) + " s (below " +
                         number_text(th.min_ttc) + " s)");
  for (const std::string& lane : m.road.against)
    r.warnings.push_back(who + " enters lane " + lane + " against its driving direction");
}

nlohmann::json optional_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

nlohmann::json users_json(const scenarios::RoadUserFigures& u) {
  return {
      {"collision", u.collision ? nlohmann::json{{"id", u.collision->user}, {"t", u.collision->t}} : nlohmann::json()},
      {"min_distance_m", optional_number(u.min_distance)},
      {"min_ttc_s", optional_number(u.min_ttc)},
      {"min_ttc_id", u.min_ttc ? nlohmann::json(u.min_ttc_user) : nlohmann::json()},
      {"min_headway_s", optional_number(u.min_headway)},
      {"min_headway_id", u.min_headway ? nlohmann::json(u.min_headway_user) : nlohmann::json()}};
}

nlohmann::json goal_json(const scenarios::GoalFigures& g) {
  return {{"reached", g.reached}, {"t", optional_number(g.t)}, {"failed", g.failed}};
}

}  // namespace

scenarios::Footprint body_footprint(const vehicle::VehicleParams& car) {
  return {car.body_length, car.body_width, (car.cog_to_front - car.cog_to_rear()) / 2.0};
}

void judge_world(FeasibilityReport& r, const WorldMotion& motion, const SimLog& log, const vehicle::VehicleParams& car,
                 const FeasibilityThresholds& th) {
  const scenarios::World& world = *motion.world;
  WorldVerdict v;
  v.road_users = static_cast<int>(world.users.size());
  v.planned_box = motion.planned_box;
  v.planned = scenarios::check_motion(world, motion.planned, motion.planned_box);
  if (!log.rows.empty())
    v.achieved = scenarios::check_motion(world, achieved_track(log, motion.t0), body_footprint(car));
  if (world.start) v.start = scenarios::check_start(world, *world.start, motion.planned);
  judge_motion(r, v.planned, "the planned footprint", th);
  if (v.achieved) judge_motion(r, *v.achieved, "the car", th);
  if (v.start && !v.start->matches)
    r.reasons.push_back("the trajectory does not start at the planning problem's initial state: " +
                        joined(v.start->failed, "; "));
  r.world = std::move(v);
  r.feasible = r.reasons.empty();
}

void add_world(nlohmann::json& out, const WorldVerdict& w) {
  nlohmann::json users = {{"count", w.road_users}, {"planned", users_json(w.planned.users)}};
  users["planned"]["footprint_m"] = {
      {"length", w.planned_box.length}, {"width", w.planned_box.width}, {"centre_ahead", w.planned_box.centre_ahead}};
  users["achieved"] = w.achieved ? users_json(w.achieved->users) : nlohmann::json();
  out["road_users"] = users;
  out["road"] = {
      {"planned_outside_s", w.planned.road.outside_s},
      {"planned_first_outside_t", optional_number(w.planned.road.first_outside)},
      {"achieved_outside_s", w.achieved ? nlohmann::json(w.achieved->road.outside_s) : nlohmann::json()},
      {"achieved_first_outside_t", w.achieved ? optional_number(w.achieved->road.first_outside) : nlohmann::json()},
      {"lanelets", w.planned.road.lanes},
      {"lane_changes", w.planned.road.lane_changes},
      {"against_direction", w.planned.road.against}};
  if (w.planned.goal) {
    const bool achieved = w.achieved && w.achieved->goal && w.achieved->goal->reached;
    out["goal"] = {{"planned_reached", w.planned.goal->reached},
                   {"achieved_reached", w.achieved ? nlohmann::json(achieved) : nlohmann::json()},
                   {"failed", w.planned.goal->failed},
                   {"planned", goal_json(*w.planned.goal)},
                   {"achieved", w.achieved && w.achieved->goal ? goal_json(*w.achieved->goal) : nlohmann::json()}};
  } else {
    out["goal"] = nullptr;
  }
  if (w.start)
    out["start"] = {{"matches", w.start->matches},
                    {"position_error_m", w.start->position_error},
                    {"orientation_error_rad", w.start->orientation_error},
                    {"velocity_error_mps", w.start->velocity_error},
                    {"time_step_error", w.start->time_step_error},
                    {"failed", w.start->failed}};
  else
    out["start"] = nullptr;
}

}  // namespace calmride::tracking
