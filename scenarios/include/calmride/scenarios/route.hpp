#pragma once
// The continuous lane centre line s -> (x, y, heading, curvature), the stations
// every ~d_nom with their lateral and speed bounds, and waypoint positions.
#include "calmride/scenarios/scenario.hpp"

#include "calmride/core/constants.hpp"

#include <Eigen/Core>

#include <vector>

namespace calmride::scenarios {

struct CentrePoint {
  double x = 0.0, y = 0.0;  // m
  double heading = 0.0;     // rad
  double curvature = 0.0;   // 1/m, positive left
  Eigen::Vector2d position() const { return {x, y}; }
  Eigen::Vector2d tangent() const;
  Eigen::Vector2d left_normal() const;
};

struct Station {
  double s = 0.0;  // m along the centre line
  CentrePoint centre;
  double y_min = 0.0, y_max = 0.0;  // m, lateral offset bounds (positive left)
  double v_min = 0.0, v_max = 0.0;  // m/s
};

struct Turn {
  double s_begin = 0.0, s_end = 0.0;  // m
  double angle = 0.0;                 // rad, signed (positive left)
  double min_radius = 0.0;            // m
};

struct RouteSummary {
  double length = 0.0;
  int left_turns = 0, right_turns = 0, roundabouts = 0;
  double min_radius = 0.0;  // m (infinity for a straight route)
  std::size_t stations = 0;
  struct SpeedBand {
    double from, to, v_min, v_max;
  };
  std::vector<SpeedBand> speed_bands;  // maximal ranges of constant speed bounds
  std::vector<Turn> turns;
};

// A route is continuous: where an imported piece starts at its own pose, the pose
// the pieces before it reach may miss it by at most these (gaps between an OpenDRIVE
// file's geometries and linked roads are refused beyond kMaxJoinGap).
inline constexpr double kMaxJoinGap = 0.01;    // m
inline constexpr double kMaxJoinTurn = 0.005;  // rad

// A point farther from the lane centre than the lane's width plus this is off the
// road (another planner's points, a trajectory file's).
inline constexpr double kOffRoadMargin = 10.0;  // m

// Minimum turning angle for a run of arcs to count as a turn (docs/SCENARIOS.md).
inline constexpr double min_turn_angle = 10.0 * core::kDegree;

class Route {
 public:
  explicit Route(Scenario scenario);  // expects a validated scenario

  const Scenario& scenario() const { return scenario_; }
  double length() const { return length_; }
  CentrePoint at(double s) const;  // s clamped to [0, length]
  const std::vector<Station>& stations() const { return stations_; }
  // Centre point plus offset times the left normal at station k.
  Eigen::Vector2d waypoint(std::size_t k, double offset) const;
  double lane_width_at(double s) const;
  double v_max_at(double s) const;
  double v_min_at(double s) const;
  // Lateral bounds (m, + left): the lane's half width less half the car's and the safety
  // margin, symmetric, except where the start opens them (Scenario::start_opening).
  double y_max_at(double s) const;
  double y_min_at(double s) const;
  // m by which the start widens the bound on `side` (+1 left, -1 right) at s beyond its own,
  // and the lane's edge with it (a footprint there is where the planning problem put it).
  double widening_at(double s, double side) const;
  // The road surface at station s and lateral offset (m, + left): height and
  // its slopes; grade (dz/ds of the lane centre) and bank (rad, + left side up).
  struct SurfacePoint {
    double z = 0.0, dz_ds = 0.0, dz_doffset = 0.0;
    double grade = 0.0, bank = 0.0;
  };
  SurfacePoint surface_at(double s, double offset) const;
  bool flat() const { return scenario_.surface.empty(); }
  RouteSummary summary() const;

 private:
  double own_bound(double s) const;
  double opening_at(double s, double side) const;
  std::size_t primitive_at(double s) const;
  Station make_station(double s) const;
  // Throws InputError where a piece's own start is not where the route reaches it.
  void check_join(const Pose2& reached, const Pose2& start, const Primitive& p) const;

  Scenario scenario_;
  std::vector<double> starts_;  // s at the start of each primitive
  std::vector<Pose2> poses_;    // pose at the start of each primitive
  double length_ = 0.0;
  std::vector<Station> stations_;
};

// Length, stations, turns, roundabouts, radius and speed bounds, for people.
std::string brief_report(const Route& route);

}  // namespace calmride::scenarios
