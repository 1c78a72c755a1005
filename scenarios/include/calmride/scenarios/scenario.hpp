#pragma once
// A scenario: the lane's centre line as a start pose plus segments, lane widths,
// speed limits, boundary speeds and station spacing. SI units inside (m, rad, m/s);
// the JSON format (docs/SCENARIOS.md) writes angles in degrees and speeds in km/h.
#include "calmride/core/vehicle_body.hpp"

#include <nlohmann/json.hpp>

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
  enum class Kind { line, arc };
  Kind kind = Kind::line;
  double length = 0.0;     // m
  double curvature = 0.0;  // 1/m, positive = turning left; 0 for lines
  double lane_width = 0.0; // m
  std::optional<double> v_max;  // m/s, segment speed limit (falls back to the scenario default)
  int segment_index = 0;        // index in the JSON "segments" array
  int roundabout = -1;          // index of the roundabout this primitive belongs to, or -1
};

// A speed limit over a distance range along the route; overrides segment limits.
struct SpeedRange {
  double from = 0.0;  // m
  double to = 0.0;    // m
  std::optional<double> v_max;  // m/s
  std::optional<double> v_min;  // m/s
};

struct Scenario {
  std::string source;  // file or "<built-in NAME>", for messages
  std::string name;
  std::string description;
  Pose2 start;
  std::vector<Primitive> primitives;
  int roundabouts = 0;
  double lane_width = 3.5;      // m, default for segments without their own
  double lane_taper_length = 20.0;  // m over which the width changes where two widths meet
  // m, the planned car's body width (lateral bounds); optional in files, default
  // the default car's; planning with a vehicle file uses that vehicle's.
  double vehicle_width = core::VehicleBody{}.width;
  double safety_margin = 0.2;   // m, kept clear on each side
  double station_spacing = 2.0; // m, nominal d_nom
  double v_max = 50.0 / 3.6;    // m/s, default speed limit
  double v_min = 1.0;           // m/s, default lower speed bound (keeps step times finite)
  double initial_speed = 0.0;   // m/s
  std::optional<double> final_speed;  // m/s
  double initial_offset = 0.0;  // m, lateral offset of the first waypoint
  std::vector<SpeedRange> speed_ranges;
  // Latitude/longitude (deg) of the start pose, to project GPS logs (optional).
  struct GeoPoint {
    double lat_deg = 0.0, lon_deg = 0.0;
  };
  std::optional<GeoPoint> geo_origin;
  // Optional "planner" object, validated by the planner's options reader.
  nlohmann::json planner_overrides;
};

// Parses and validates scenario JSON. `source` names the file in messages.
// Throws calmride::InputError naming the field and value on any problem.
Scenario parse_scenario(const nlohmann::json& document, const std::string& source);
Scenario read_scenario_file(const std::string& path);

// Built-in scenarios, embedded in the binary at build time.
struct BuiltinInfo {
  std::string name;
  std::string description;
};
std::vector<BuiltinInfo> builtin_scenarios();
// NAME of a built-in, or a path to a JSON file.
Scenario load_scenario(const std::string& name_or_path);
inline constexpr const char* default_scenario_name = "a12-exit";

}  // namespace calmride::scenarios
