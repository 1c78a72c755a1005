#include "calmride/scenarios/scenario.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>
#include <utility>

namespace calmride::scenarios {
namespace {

constexpr double kDeg = core::kDegree;
constexpr double kKmh = 1.0 / 3.6;

double positive(const JsonFields& f, const std::string& key) {
  const double value = f.number(key);
  if (value <= 0.0) f.fail(key, number_text(value), "must be positive");
  return value;
}

// A turning angle in degrees: non-zero, at most one full turn.
double angle(const JsonFields& f, const std::string& key, bool must_be_positive) {
  const double value = f.number(key);
  if (value == 0.0) f.fail(key, number_text(value), "must not be zero");
  if (std::abs(value) > 360.0) f.fail(key, number_text(value), "must be within [-360, 360] degrees");
  if (must_be_positive && value < 0.0) f.fail(key, number_text(value), "must be positive (its direction is fixed)");
  return value * kDeg;
}

std::optional<double> speed_kmh(const JsonFields& f, const std::string& key) {
  auto value = f.optional_number(key);
  if (value && *value <= 0.0) f.fail(key, number_text(*value), "must be positive");
  if (value) *value *= kKmh;
  return value;
}

void check_lane_width(const JsonFields& f, const std::string& key, double lane_width, const Scenario& s) {
  if (lane_width <= 0.0) f.fail(key, number_text(lane_width), "must be positive");
  const double needed = s.vehicle_width + 2.0 * s.safety_margin;
  if (lane_width < needed)
    f.fail(key, number_text(lane_width),
           "lane is narrower than vehicle_width + 2 * safety_margin = " + number_text(needed) + " m");
}

void add_arc(Scenario& s, const JsonFields& f, const std::string& radius_key, double radius, double signed_angle,
             double lane_width, std::optional<double> v_max, int segment, int roundabout) {
  if (radius <= lane_width / 2.0)
    f.fail(radius_key, number_text(radius), "radius must exceed half the lane width (" + number_text(lane_width / 2.0) + " m)");
  Primitive p;
  p.kind = Primitive::Kind::arc;
  p.length = radius * std::abs(signed_angle);
  p.curvature = (signed_angle > 0.0 ? 1.0 : -1.0) / radius;
  p.lane_width = lane_width;
  p.v_max = v_max;
  p.segment_index = segment;
  p.roundabout = roundabout;
  s.primitives.push_back(p);
}

void parse_segment(Scenario& s, const JsonFields& f, int index) {
  const std::string type = f.string("type");
  const double lane_width = f.number("lane_width", s.lane_width);
  if (f.has("lane_width")) check_lane_width(f, "lane_width", lane_width, s);
  const auto v_max = speed_kmh(f, "speed_limit_kmh");
  f.string("label", "");  // free text, for people reading the file
  if (type == "line") {
    Primitive p;
    p.length = positive(f, "length");
    p.lane_width = lane_width;
    p.v_max = v_max;
    p.segment_index = index;
    s.primitives.push_back(p);
  } else if (type == "arc") {
    const double radius = positive(f, "radius");
    add_arc(s, f, "radius", radius, angle(f, "angle_deg", false), lane_width, v_max, index, -1);
  } else if (type == "roundabout") {
    // Right-hand traffic: enter turning right, circulate counter-clockwise, exit turning right.
    const int id = s.roundabouts++;
    const double entry_radius = positive(f, "entry_radius");
    const double entry_angle = angle(f, "entry_angle_deg", true);
    const double radius = positive(f, "radius");
    const double sweep = angle(f, "sweep_deg", true);
    const double exit_radius = positive(f, "exit_radius");
    const double exit_angle = angle(f, "exit_angle_deg", true);
    add_arc(s, f, "entry_radius", entry_radius, -entry_angle, lane_width, v_max, index, id);
    add_arc(s, f, "radius", radius, sweep, lane_width, v_max, index, id);
    add_arc(s, f, "exit_radius", exit_radius, -exit_angle, lane_width, v_max, index, id);
  } else {
    f.fail("type", "\"" + type + "\"", "expected \"line\", \"arc\" or \"roundabout\"");
  }
  f.reject_unknown_keys();
}

}  // namespace

Scenario parse_scenario(const nlohmann::json& document, const std::string& source) {
  const JsonFields f(document, source, "");
  Scenario s;
  s.source = source;
  s.name = f.string("name");
  if (s.name.empty()) f.fail("name", "\"\"", "must not be empty");
  s.description = f.string("description", "");

  const JsonFields start = f.object("start");
  s.start.x = start.number("x");
  s.start.y = start.number("y");
  s.start.heading = start.number("heading_deg") * kDeg;
  for (const auto& [key, value] : {std::pair<const char*, double>{"x", s.start.x}, {"y", s.start.y}})
    if (std::abs(value) > core::kMaxCoordinate)
      start.fail(key, number_text(value), "is implausibly far from the origin (more than 10 000 km); use local coordinates");
  start.reject_unknown_keys();

  if (f.has("vehicle_width")) s.vehicle_width = positive(f, "vehicle_width");
  s.safety_margin = f.number("safety_margin", s.safety_margin);
  if (s.safety_margin < 0.0) f.fail("safety_margin", number_text(s.safety_margin), "must not be negative");
  s.lane_width = f.number("lane_width", s.lane_width);
  check_lane_width(f, "lane_width", s.lane_width, s);
  s.lane_taper_length = f.number("lane_taper_length", s.lane_taper_length);
  if (s.lane_taper_length < 0.0) f.fail("lane_taper_length", number_text(s.lane_taper_length), "must not be negative");
  s.station_spacing = positive(f, "station_spacing");
  if (auto v = speed_kmh(f, "speed_limit_kmh")) s.v_max = *v;
  if (auto v = speed_kmh(f, "min_speed_kmh")) s.v_min = *v;
  if (s.v_min > s.v_max)
    f.fail("min_speed_kmh", number_text(s.v_min * 3.6),
           "exceeds speed_limit_kmh = " + number_text(s.v_max * 3.6));
  s.initial_speed = positive(f, "initial_speed_kmh") * kKmh;
  s.final_speed = speed_kmh(f, "final_speed_kmh");
  s.initial_offset = f.number("initial_offset", 0.0);

  const nlohmann::json& segments = f.array("segments");
  for (std::size_t i = 0; i < segments.size(); ++i) parse_segment(s, f.element(segments, i, "segments"), static_cast<int>(i));
  double length = 0.0;
  for (const Primitive& p : s.primitives) {
    length += p.length;
    const double v_max = p.v_max.value_or(s.v_max);
    if (s.v_min > v_max)
      throw InputError(source, "segments[" + std::to_string(p.segment_index) + "].speed_limit_kmh",
                       number_text(v_max * 3.6), "is below min_speed_kmh = " + number_text(s.v_min * 3.6));
  }

  if (const nlohmann::json* ranges = f.raw("speed_limits")) {
    if (!ranges->is_array()) f.fail("speed_limits", json_excerpt(*ranges), "expected an array");
    for (std::size_t i = 0; i < ranges->size(); ++i) {
      const JsonFields r = f.element(*ranges, i, "speed_limits");
      SpeedRange range;
      range.from = r.number("from");
      range.to = r.number("to");
      if (range.from < 0.0) r.fail("from", number_text(range.from), "must not be negative");
      if (range.to <= range.from) r.fail("to", number_text(range.to), "must exceed from = " + number_text(range.from));
      if (range.from >= length)
        r.fail("from", number_text(range.from), "is beyond the route end at " + number_text(length) + " m");
      range.v_max = speed_kmh(r, "speed_limit_kmh");
      range.v_min = speed_kmh(r, "min_speed_kmh");
      if (!range.v_max && !range.v_min) r.fail("speed_limit_kmh", "", "a range needs speed_limit_kmh or min_speed_kmh");
      if (range.v_min.value_or(s.v_min) > range.v_max.value_or(s.v_max))
        r.fail("min_speed_kmh", number_text(range.v_min.value_or(s.v_min) * 3.6),
               "exceeds the range's speed limit " + number_text(range.v_max.value_or(s.v_max) * 3.6) + " km/h");
      r.reject_unknown_keys();
      s.speed_ranges.push_back(range);
    }
  }
  constexpr double kMaxLength = 1e6, kMaxStations = 2e5;  // m; keeps problem sizes sane
  if (length > kMaxLength)
    f.fail("segments", number_text(length), "route is longer than 1000 km");
  if (length / s.station_spacing > kMaxStations)
    f.fail("station_spacing", number_text(s.station_spacing),
           "gives more than 200000 stations over " + number_text(length) + " m");
  if (s.station_spacing > length)
    f.fail("station_spacing", number_text(s.station_spacing),
           "is longer than the route (" + number_text(length) + " m)");

  if (f.has("geo_origin")) {
    const JsonFields g = f.object("geo_origin");
    Scenario::GeoPoint geo{g.number("lat_deg"), g.number("lon_deg")};
    if (std::abs(geo.lat_deg) > 85.0) g.fail("lat_deg", number_text(geo.lat_deg), "must be within [-85, 85] degrees");
    if (std::abs(geo.lon_deg) > 180.0) g.fail("lon_deg", number_text(geo.lon_deg), "must be within [-180, 180] degrees");
    g.reject_unknown_keys();
    s.geo_origin = geo;
  }
  if (const nlohmann::json* planner = f.raw("planner")) {
    if (!planner->is_object()) f.fail("planner", json_excerpt(*planner), "expected a JSON object");
    s.planner_overrides = *planner;
  }
  f.reject_unknown_keys();
  return s;
}

Scenario read_scenario_file(const std::string& path) { return parse_scenario(read_json_file(path), path); }

}  // namespace calmride::scenarios
