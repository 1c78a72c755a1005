#pragma once
// The world checks (docs/VALIDATION.md): a footprint moving through a World against
// its road users (collision, distance, time to collision, time headway), its road
// (outside the union of its lanes, lanes entered, lane changes, lanes driven against
// their direction), and its planning problem's goal and start. One module for the
// planned states (the benchmark's rectangle) and the achieved motion (the car's body).
#include "calmride/scenarios/world.hpp"

#include <optional>
#include <string>
#include <vector>

namespace calmride::scenarios {

// A rectangle centred `centre_ahead` m ahead of a state's position along its heading.
struct Footprint {
  double length = 0.0, width = 0.0, centre_ahead = 0.0;  // m
};

// States in time order: t in the world's time (s from its step 0), position (m), heading (rad), speed (m/s).
struct MotionTrack {
  std::vector<double> t, x, y, heading, v;
  std::size_t size() const { return t.size(); }
};

struct WorldCheckOptions {
  double sample_dt = 0.01;       // s: the footprint is checked at least this often between states
  double ttc_horizon = 10.0;     // s: road users closing later count as no time to collision
  double screening_dt = 0.1;     // s between the samples that screen time to collision and headway
  double road_tolerance = 0.02;  // m a footprint's outline may lie beyond the road's (numerical gaps)
};

struct Collision {
  std::string user;  // the road user's id
  double t = 0.0;    // s
};

struct RoadUserFigures {
  std::optional<Collision> collision;  // the first
  std::optional<double> min_distance;  // m, footprint to footprint (none: no road user was there)
  std::optional<double> min_ttc;  // s, constant-velocity time to collision (none: nobody closing within the horizon)
  std::string min_ttc_user;
  double min_ttc_at = 0.0;            // s
  std::optional<double> min_headway;  // s, gap to a road user ahead in the same lane over own speed
  std::string min_headway_user;
};

struct RoadFigures {
  double outside_s = 0.0;               // s with part of the footprint outside every lane
  std::optional<double> first_outside;  // s
  std::vector<std::string> lanes;       // entered, in order (the lane under the footprint's centre)
  int lane_changes = 0;                 // moves into a lane that is neither successor nor predecessor
  std::vector<std::string> against;     // lanes entered against their driving direction
};

struct GoalFigures {
  bool reached = false;
  std::optional<double> t;          // s, of the first state that reaches it
  std::vector<std::string> failed;  // the conditions never met (or never met together)
};

struct MotionFigures {
  RoadUserFigures users;
  RoadFigures road;
  std::optional<GoalFigures> goal;  // none without a goal
};

MotionFigures check_motion(const World& world, const MotionTrack& track, const Footprint& box,
                           const WorldCheckOptions& options = {});

// The goal region against the track's own states (not between them, as CommonRoad checks it).
GoalFigures check_goal(const World& world, const std::vector<GoalState>& goal, const MotionTrack& track);

// The first state against the planning problem's initial state, with CommonRoad's tolerances:
// 0.1 m in x and y, 0.1 rad, 2.0 m/s, and the same time step.
struct StartFigures {
  bool matches = false;
  double position_error = 0.0, orientation_error = 0.0, velocity_error = 0.0;  // m, rad, m/s
  int time_step_error = 0;
  std::vector<std::string> failed;
};
StartFigures check_start(const World& world, const StartState& start, const MotionTrack& track);

// The lane under p: of those containing it, `previous` if it does, else the one whose
// direction is nearest `heading`; null on no lane.
const RoadLane* lane_at(const World& world, const Eigen::Vector2d& p, double heading,
                        const RoadLane* previous = nullptr);

}  // namespace calmride::scenarios
