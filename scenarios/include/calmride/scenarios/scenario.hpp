#pragma once
// A scenario: the lane's centre line as a start pose plus segments, lane widths,
// speed limits, the road surface (grade, bank), boundary speeds and station
// spacing. SI units inside (m, rad, m/s); the JSON format (docs/SCENARIOS.md)
// writes angles in degrees and speeds in km/h. Roads imported from OpenDRIVE
// (opendrive.hpp) become the same structure.
#include "calmride/core/vehicle_body.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace calmride::scenarios {

struct Pose2 {
  double x = 0.0;        // m, world east
  double y = 0.0;        // m, world north
  double heading = 0.0;  // rad, counter-clockwise from +x
};

// One geometric primitive of the centre line after expanding composite segments.
struct Primitive {
  enum class Kind { line, arc, spiral };
  Kind kind = Kind::line;
  double length = 0.0;         // m
  double curvature = 0.0;      // 1/m at the start, positive = turning left; 0 for lines
  double curvature_end = 0.0;  // 1/m at the end (linear in arc length between); = curvature for lines and arcs
  // The pose where it starts, when known exactly (imported roads); otherwise it
  // continues from the end of the previous primitive.
  std::optional<Pose2> start;
  double lane_width = 0.0;      // m
  std::optional<double> v_max;  // m/s, segment speed limit (falls back to the scenario default)
  int segment_index = 0;        // index in the JSON "segments" array
  int roundabout = -1;          // index of the roundabout this primitive belongs to, or -1
  std::string label;            // where an imported piece comes from (road, lane, s), for messages
};

// A speed limit over a distance range along the route; overrides segment limits.
struct SpeedRange {
  double from = 0.0;            // m
  double to = 0.0;              // m
  std::optional<double> v_max;  // m/s
  std::optional<double> v_min;  // m/s
};

// The road surface along the route: the lane centre's height and the bank angle
// at station s, joined by cubic Hermite interpolation between knots. Height at
// lateral offset d (m, + left): z + d tan(bank). No knots: flat at z = 0.
struct SurfaceKnot {
  double s = 0.0;          // m along the route
  double z = 0.0;          // m, lane centre height
  double grade = 0.0;      // dz/ds (rise over run)
  double bank = 0.0;       // rad, positive = left side up
  double bank_rate = 0.0;  // rad/m
};

// A lane of a road near the route, for drawing and the world's road (world.hpp): its two
// edges sampled side by side (world coordinates, z up), its OpenDRIVE type, and where known
// its id, driving direction and speed limit.
struct LaneStrip {
  std::string type;  // "driving", "shoulder", "sidewalk", ...
  std::vector<Eigen::Vector3d> left, right;
  bool on_route = false;        // the lane the route follows
  std::string id;               // "road 1 lane -1 s 0" (OpenDRIVE), "" where unknown
  bool along = true;            // traffic drives in the order of the points (OpenDRIVE right lanes; right-hand traffic)
  std::optional<double> v_max;  // m/s
};

// Another road user as recorded (CommonRoad obstacles), for drawing only: a box
// through its states, at times from the route's start; static ones have one state.
struct MovingBox {
  std::string label;                 // "dynamic obstacle 42 (car)"
  double length = 4.5, width = 1.8;  // m
  struct State {
    double t = 0.0;                          // s after the route's start
    double x = 0.0, y = 0.0, heading = 0.0;  // m, rad
  };
  std::vector<State> states;  // by time
  // Where it is at t (s): between states linearly (heading the short way round); one
  // state: always there; otherwise nowhere before the first state or after the last.
  std::optional<State> at(double t) const;
  // Between two of `states` (by time) at t, nowhere before the first or after the last.
  static std::optional<State> between(const std::vector<State>& states, double t);
  // The same from `segment` on (in/out: the state at or before t, a cursor for times in order).
  static std::optional<State> between(const std::vector<State>& states, double t, std::size_t& segment);
};

struct Scenario {
  std::string source;  // file or "<built-in NAME>", for messages
  std::string name;
  std::string description;
  Pose2 start;
  std::vector<Primitive> primitives;
  int roundabouts = 0;
  double lane_width = 3.5;          // m, default for segments without their own
  double lane_taper_length = 20.0;  // m over which the width changes where two widths meet
  // m, the planned car's body width (lateral bounds); optional in files, default
  // the default car's; planning with a vehicle file uses that vehicle's.
  double vehicle_width = core::VehicleBody{}.width;
  double safety_margin = 0.2;         // m, kept clear on each side
  double station_spacing = 2.0;       // m, nominal d_nom
  double v_max = 50.0 / 3.6;          // m/s, default speed limit
  double v_min = 1.0;                 // m/s, default lower speed bound (keeps step times finite)
  double initial_speed = 0.0;         // m/s
  std::optional<double> final_speed;  // m/s
  double initial_offset = 0.0;        // m, lateral offset of the first waypoint
  // m over which the lateral bounds close, linearly, from an initial offset beyond them to
  // their own (a CommonRoad start off the lane's centre); 0: no opening, the offset must fit.
  double start_opening = 0.0;
  std::vector<SpeedRange> speed_ranges;
  std::vector<SurfaceKnot> surface;    // empty: flat
  std::vector<LaneStrip> lanes_drawn;  // imported roads: every lane of the roads on the route
  std::vector<MovingBox> boxes_drawn;  // CommonRoad obstacles
  std::optional<double> time_step;     // s per step of the file's recorded states (CommonRoad timeStepSize)
  // Latitude/longitude (deg) of the start pose, to project GPS logs (optional).
  struct GeoPoint {
    double lat_deg = 0.0, lon_deg = 0.0;
  };
  std::optional<GeoPoint> geo_origin;
  // Imported OpenDRIVE roads with a header offset or geoReference: where the
  // scenario's frame (the file's inertial x, y, z, in which calmride simulates) sits
  // in the georeferenced one. A point is turned by `heading` about z, then moved by
  // (x, y, z); geo_reference is the header's PROJ string, as written.
  struct MapFrame {
    std::string geo_reference;
    double x = 0.0, y = 0.0, z = 0.0, heading = 0.0;  // m, rad
    Pose2 to_map(const Pose2& p) const;               // heading + this heading
  };
  std::optional<MapFrame> map_frame;
  // Optional "planner" object, validated by the planner's options reader.
  nlohmann::json planner_overrides;
  // Optional "disturbances" object for drives, validated by the tracking library's reader.
  nlohmann::json disturbances;
};

// A lane's centre may turn no tighter than half the lane's width, or its inner edge
// would fold back on itself: one rule for JSON segments and imported roads.
inline bool radius_fits_lane(double curvature, double lane_width) { return std::abs(curvature) * lane_width < 2.0; }

// Which part of a road file a route follows. OpenDRIVE: empty roads, from the
// first road, following successors while they are unambiguous; no lane, the
// first right-hand driving lane. CommonRoad: lanelets, each a successor of the
// one before; without, the planning problem (the file's first by default).
struct RoadSelection {
  RoadSelection(std::vector<std::string> roads_ = {}, std::optional<int> lane_ = {})  // NOLINT: {roads, lane}
      : roads(std::move(roads_)), lane(lane_) {}
  std::vector<std::string> roads;
  std::optional<int> lane;
  std::vector<std::string> lanelets;
  std::optional<std::string> planning_problem;
  std::optional<double> centre_band;  // m the route may leave the lanelets' centre points (default kCentreBand)
  bool empty() const { return opendrive_empty() && commonroad_empty(); }
  bool opendrive_empty() const { return roads.empty() && !lane; }
  bool commonroad_empty() const { return lanelets.empty() && !planning_problem && !centre_band; }
};

// Parses and validates scenario JSON. `source` names the file in messages (an
// "opendrive" file is relative to it); `selection` overrides that block's
// roads and lane. Throws calmride::InputError naming the field and value.
Scenario parse_scenario(const nlohmann::json& document, const std::string& source, const RoadSelection& selection = {});
Scenario read_scenario_file(const std::string& path, const RoadSelection& selection = {});

// A lane whose centre runs through points (a lane CSV: x, y and an optional v_max,
// m/s; docs/SCENARIOS.md): a clothoid from each point to the next, starting at the
// point with the tangent of the circle through it and its neighbours, lane_width wide. Points closer than 0.5 m
// to the one kept before are dropped; the initial speed is the limit at the first point.
// InputError naming the source and the row.
struct LanePoints {
  std::vector<double> x, y;
  std::vector<int> rows;         // the file's line of each point, for messages
  std::optional<double> v_max;   // m/s, the lane's speed limit (default: the scenario default)
  std::vector<double> v_max_at;  // m/s from each point to the next (empty: v_max throughout)
};
inline constexpr double kPointsLaneWidth = 3.5;  // m
Scenario points_scenario(const LanePoints& points, const std::string& source);
LanePoints read_lane_points(const std::string& path);  // the CSV (x, y required)

// A scenario named on the command line or in a run: a built-in NAME, a JSON
// file, or an OpenDRIVE file, with an optional road selection. Written as
// text "PATH" or "PATH#road=12,7,31&lane=-1" (plans store this form).
struct ScenarioRef {
  std::string name_or_path;
  RoadSelection selection;
};
ScenarioRef parse_scenario_ref(const std::string& text);
std::string to_string(const ScenarioRef& ref);
// The parts of a selection as front ends take them, checked (InputError naming `source`):
// road ids "12,7,31" (none empty) and a lane id (non-zero, within +-1000).
std::vector<std::string> parse_road_ids(const std::string& text, const std::string& source,
                                        const std::string& field = "road");
int checked_lane_id(long lane, const std::string& source);
// CommonRoad: how far (m) the route may leave the lanelets' centre points, within (0, 1].
inline constexpr double kCentreBand = 0.03;
double checked_centre_band(double band, const std::string& source);

// Built-in scenarios, embedded in the binary at build time.
struct BuiltinInfo {
  std::string name;
  std::string description;
};
std::vector<BuiltinInfo> builtin_scenarios();
bool is_builtin(const std::string& name);
// A built-in NAME, a JSON scenario file or an OpenDRIVE file (.xodr), with a
// road selection for OpenDRIVE roads ("#road=...&lane=..." as in ScenarioRef).
Scenario load_scenario(const std::string& ref_text);
// What `calmride scenarios --file` prints for an OpenDRIVE or CommonRoad file (by its root element).
std::string describe_road_file(const std::string& path);
Scenario load_scenario(const ScenarioRef& ref);
inline constexpr const char* default_scenario_name = "a12-exit";

}  // namespace calmride::scenarios
