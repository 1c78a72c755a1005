#include "calmride/scenarios/scenario.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "files.hpp"

#include <algorithm>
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
  if (!radius_fits_lane(1.0 / radius, lane_width))
    f.fail(radius_key, number_text(radius),
           "radius must exceed half the lane width (" + number_text(lane_width / 2.0) + " m)");
  Primitive p;
  p.kind = Primitive::Kind::arc;
  p.length = radius * std::abs(signed_angle);
  p.curvature = p.curvature_end = (signed_angle > 0.0 ? 1.0 : -1.0) / radius;
  p.lane_width = lane_width;
  p.v_max = v_max;
  p.segment_index = segment;
  p.roundabout = roundabout;
  s.primitives.push_back(p);
}

// A grade (rise over run) and bank angle (rad, + left side up) per primitive.
struct Slope {
  double grade = 0.0, bank = 0.0;
};

void parse_segment(Scenario& s, const JsonFields& f, int index, std::vector<Slope>& slopes) {
  const std::string type = f.string("type");
  Slope slope;
  slope.grade = f.number("grade_percent", 0.0) / 100.0;
  if (std::abs(slope.grade) > 0.3)
    f.fail("grade_percent", number_text(slope.grade * 100.0), "must be within [-30, 30] %");
  slope.bank = f.number("bank_deg", 0.0) * kDeg;
  if (std::abs(slope.bank) > 15.0 * kDeg)
    f.fail("bank_deg", number_text(slope.bank / kDeg), "must be within [-15, 15] degrees");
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
  } else if (type == "spiral") {
    // A clothoid: curvature linear in arc length from curvature_start to curvature_end (1/m, + left).
    Primitive p;
    p.kind = Primitive::Kind::spiral;
    p.length = positive(f, "length");
    p.curvature = f.number("curvature_start");
    p.curvature_end = f.number("curvature_end");
    for (const char* key : {"curvature_start", "curvature_end"})
      if (!radius_fits_lane(f.number(key), lane_width))
        f.fail(key, number_text(f.number(key)),
               "the radius must exceed half the lane width (" + number_text(lane_width / 2.0) + " m)");
    if (p.curvature == p.curvature_end)
      f.fail("curvature_end", number_text(p.curvature_end), "equals curvature_start: use a line or an arc");
    p.lane_width = lane_width;
    p.v_max = v_max;
    p.segment_index = index;
    s.primitives.push_back(p);
  } else {
    f.fail("type", "\"" + type + "\"", "expected \"line\", \"arc\", \"spiral\" or \"roundabout\"");
  }
  slopes.resize(s.primitives.size(), slope);
  f.reject_unknown_keys();
}

// Surface knots from per-primitive grades and banks: constant within a
// primitive, changing over the lane taper length centred on each joint (the
// grade linearly, so the height is C1; the bank smoothly). Flat: no knots.
std::vector<SurfaceKnot> surface_knots(const Scenario& sc, const std::vector<Slope>& slopes) {
  if (std::all_of(slopes.begin(), slopes.end(), [](const Slope& x) { return x.grade == 0.0 && x.bank == 0.0; }))
    return {};
  std::vector<SurfaceKnot> knots;
  const auto& prims = sc.primitives;
  double s = 0.0, z = 0.0;
  auto add = [&](double at, const Slope& slope) {
    z += slope.grade * (at - s);  // constant grade since the last knot
    s = at;
    knots.push_back({at, z, slope.grade, slope.bank, 0.0});
  };
  knots.push_back({0.0, 0.0, slopes.front().grade, slopes.front().bank, 0.0});
  double joint = 0.0;
  for (std::size_t i = 0; i + 1 < prims.size(); ++i) {
    joint += prims[i].length;
    const Slope &a = slopes[i], &b = slopes[i + 1];
    if (a.grade == b.grade && a.bank == b.bank) continue;
    const double half = std::min({sc.lane_taper_length / 2.0, prims[i].length / 2.0, prims[i + 1].length / 2.0});
    if (half <= 0.0) continue;
    add(joint - half, a);
    z += (a.grade - b.grade) * half;  // add() applies b's grade over the ramp; its mean grade is that of a and b
    add(joint + half, b);
  }
  double length = 0.0;
  for (const Primitive& p : prims) length += p.length;
  add(length, slopes.back());
  return knots;
}

}  // namespace

namespace {

// Name, widths, margins, spacing and speeds.
void parse_basics(const JsonFields& f, Scenario& s) {
  s.name = f.string("name");
  if (s.name.empty()) f.fail("name", "\"\"", "must not be empty");
  s.description = f.string("description", "");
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
    f.fail("min_speed_kmh", number_text(s.v_min * 3.6), "exceeds speed_limit_kmh = " + number_text(s.v_max * 3.6));
  s.initial_speed = positive(f, "initial_speed_kmh") * kKmh;
  s.final_speed = speed_kmh(f, "final_speed_kmh");
  s.initial_offset = f.number("initial_offset", 0.0);
}

// "opendrive": {"file", "roads", "lane"}; `selection` (--road, --lane) overrides the file's choice.
void parse_opendrive_road(const JsonFields& f, const RoadSelection& selection, Scenario& s) {
  if (f.has("segments") || f.has("start"))
    f.fail("opendrive", "",
           "a scenario takes its road either from \"opendrive\" or from \"start\" and \"segments\", not both");
  const JsonFields od = f.object("opendrive");
  RoadSelection chosen;
  if (const nlohmann::json* roads = od.raw("roads")) {
    if (!roads->is_array()) od.fail("roads", json_excerpt(*roads), "expected an array of road ids");
    for (const nlohmann::json& id : *roads) {
      if (!id.is_string() && !id.is_number_integer())
        od.fail("roads", json_excerpt(id), "road ids are strings or integers");
      chosen.roads.push_back(id.is_string() ? id.get<std::string>() : std::to_string(id.get<long long>()));
    }
  }
  if (od.has("lane")) {
    const double lane = od.number("lane");
    if (lane != std::round(lane) || lane == 0.0 || std::abs(lane) > 1000.0)
      od.fail("lane", number_text(lane), "must be a non-zero integer lane id");
    chosen.lane = static_cast<int>(lane);
  }
  const std::string file = od.string("file");
  od.reject_unknown_keys();
  if (!selection.roads.empty()) chosen.roads = selection.roads;
  if (selection.lane) chosen.lane = selection.lane;
  opendrive::import_route(internal::network_for(file, s.source), chosen, s);
}

// "start" and "segments": the centre line from its primitives, and the road surface.
void parse_segment_road(const JsonFields& f, Scenario& s) {
  const JsonFields start = f.object("start");
  s.start.x = start.number("x");
  s.start.y = start.number("y");
  s.start.heading = start.number("heading_deg") * kDeg;
  for (const auto& [key, value] : {std::pair<const char*, double>{"x", s.start.x}, {"y", s.start.y}})
    if (std::abs(value) > core::kMaxCoordinate)
      start.fail(key, number_text(value),
                 "is implausibly far from the origin (more than 10 000 km); use local coordinates");
  start.reject_unknown_keys();
  const nlohmann::json& segments = f.array("segments");
  std::vector<Slope> slopes;
  for (std::size_t i = 0; i < segments.size(); ++i)
    parse_segment(s, f.element(segments, i, "segments"), static_cast<int>(i), slopes);
  s.surface = surface_knots(s, slopes);
}

// The route length (m); every primitive's speed limit must allow min_speed_kmh.
double checked_length(const Scenario& s) {
  double length = 0.0;
  for (const Primitive& p : s.primitives) {
    length += p.length;
    const double v_max = p.v_max.value_or(s.v_max);
    if (s.v_min > v_max)
      throw InputError(
          s.source,
          p.label.empty() ? "segments[" + std::to_string(p.segment_index) + "].speed_limit_kmh" : p.label + " speed",
          number_text(v_max * 3.6), "is below min_speed_kmh = " + number_text(s.v_min * 3.6));
  }
  return length;
}

// "speed_limits": ranges [from, to) m with their own limit and/or minimum speed.
void parse_speed_ranges(const JsonFields& f, double length, Scenario& s) {
  const nlohmann::json* ranges = f.raw("speed_limits");
  if (!ranges) return;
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

// Problem sizes kept sane: at most 1000 km and 200 000 stations, at least one station interval.
void check_size(const JsonFields& f, double length, const Scenario& s) {
  if (length > core::kMaxRouteLength) f.fail("segments", number_text(length), "route is longer than 1000 km");
  if (length / s.station_spacing > core::kMaxStations)
    f.fail("station_spacing", number_text(s.station_spacing),
           "gives more than 200000 stations over " + number_text(length) + " m");
  if (s.station_spacing > length)
    f.fail("station_spacing", number_text(s.station_spacing),
           "is longer than the route (" + number_text(length) + " m)");
}

// "geo_origin", "disturbances" and "planner".
void parse_extras(const JsonFields& f, Scenario& s) {
  if (f.has("geo_origin")) {
    const JsonFields g = f.object("geo_origin");
    Scenario::GeoPoint geo{g.number("lat_deg"), g.number("lon_deg")};
    if (std::abs(geo.lat_deg) > 85.0) g.fail("lat_deg", number_text(geo.lat_deg), "must be within [-85, 85] degrees");
    if (std::abs(geo.lon_deg) > 180.0)
      g.fail("lon_deg", number_text(geo.lon_deg), "must be within [-180, 180] degrees");
    g.reject_unknown_keys();
    s.geo_origin = geo;
  }
  if (const nlohmann::json* disturbances = f.raw("disturbances")) {
    if (!disturbances->is_object()) f.fail("disturbances", json_excerpt(*disturbances), "expected a JSON object");
    s.disturbances = *disturbances;
  }
  if (const nlohmann::json* planner = f.raw("planner")) {
    if (!planner->is_object()) f.fail("planner", json_excerpt(*planner), "expected a JSON object");
    s.planner_overrides = *planner;
  }
}

}  // namespace

Scenario parse_scenario(const nlohmann::json& document, const std::string& source, const RoadSelection& selection) {
  const JsonFields f(document, source, "");
  Scenario s;
  s.source = source;
  parse_basics(f, s);
  if (f.has("opendrive")) {
    if (!selection.commonroad_empty())
      throw InputError(source, "--lanelet/--planning-problem/--centre-band", "", "apply only to CommonRoad files");
    parse_opendrive_road(f, selection, s);
  } else {
    if (!selection.empty())
      throw InputError(source,
                       selection.commonroad_empty() ? "--road/--lane" : "--lanelet/--planning-problem/--centre-band",
                       "", "select roads of OpenDRIVE and CommonRoad files; this scenario's road is its segments");
    parse_segment_road(f, s);
  }
  const double length = checked_length(s);
  parse_speed_ranges(f, length, s);
  check_size(f, length, s);
  parse_extras(f, s);
  f.reject_unknown_keys();
  return s;
}

Scenario read_scenario_file(const std::string& path, const RoadSelection& selection) {
  return parse_scenario(read_json_file(path), path, selection);
}

Pose2 Scenario::MapFrame::to_map(const Pose2& p) const {
  const double c = std::cos(heading), sn = std::sin(heading);
  return {c * p.x - sn * p.y + x, sn * p.x + c * p.y + y, p.heading + heading};
}

std::optional<MovingBox::State> MovingBox::at(double t) const {
  if (states.size() == 1) return states.front();
  return between(states, t);
}

std::optional<MovingBox::State> MovingBox::between(const std::vector<State>& states, double t) {
  std::size_t segment = 0;
  return between(states, t, segment);
}

std::optional<MovingBox::State> MovingBox::between(const std::vector<State>& states, double t, std::size_t& segment) {
  if (states.empty() || t < states.front().t || t > states.back().t) return std::nullopt;
  if (states.size() == 1) return states.front();
  if (segment + 1 >= states.size() || states[segment].t > t) segment = 0;
  while (segment + 2 < states.size() && states[segment + 1].t <= t) ++segment;
  const State& a = states[segment];
  const State& b = states[segment + 1];
  if (t >= b.t) return b;
  const double u = (t - a.t) / (b.t - a.t);
  return State{t, a.x + u * (b.x - a.x), a.y + u * (b.y - a.y),
               a.heading + u * std::remainder(b.heading - a.heading, 2.0 * M_PI)};
}

}  // namespace calmride::scenarios
