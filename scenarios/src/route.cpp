#include "calmride/scenarios/route.hpp"
#include "calmride/core/constants.hpp"
#include "calmride/scenarios/surface.hpp"

#include "calmride/core/text.hpp"
#include "clothoid.hpp"

#include <sstream>

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calmride::scenarios {
namespace {

double end_curvature(const Primitive& p) { return p.kind == Primitive::Kind::spiral ? p.curvature_end : p.curvature; }
double rate_of(const Primitive& p) { return (end_curvature(p) - p.curvature) / p.length; }

// Cubic Hermite interpolation of the knots' (z, grade) and (bank, bank rate)
// at s; linear beyond the ends.
struct Hermite {
  double value, slope;
};
std::pair<Hermite, Hermite> hermite(const std::vector<SurfaceKnot>& knots, double s) {
  const auto linear = [](const SurfaceKnot& k, double ds) {
    return std::pair<Hermite, Hermite>{{k.z + k.grade * ds, k.grade}, {k.bank + k.bank_rate * ds, k.bank_rate}};
  };
  if (s <= knots.front().s) return linear(knots.front(), s - knots.front().s);
  if (s >= knots.back().s) return linear(knots.back(), s - knots.back().s);
  const auto it =
      std::upper_bound(knots.begin(), knots.end(), s, [](double x, const SurfaceKnot& k) { return x < k.s; });
  const SurfaceKnot& a = *(it - 1);
  const SurfaceKnot& b = *it;
  const double h = b.s - a.s, u = (s - a.s) / h;
  const double h00 = (1 + 2 * u) * (1 - u) * (1 - u), h10 = u * (1 - u) * (1 - u), h01 = u * u * (3 - 2 * u),
               h11 = u * u * (u - 1);
  const double d00 = (6 * u * u - 6 * u) / h, d10 = 3 * u * u - 4 * u + 1, d01 = -d00, d11 = 3 * u * u - 2 * u;
  const auto blend = [&](double va, double da, double vb, double db) {
    return Hermite{h00 * va + h10 * h * da + h01 * vb + h11 * h * db, d00 * va + d10 * da + d01 * vb + d11 * db};
  };
  return {blend(a.z, a.grade, b.z, b.grade), blend(a.bank, a.bank_rate, b.bank, b.bank_rate)};
}

}  // namespace

Eigen::Vector2d CentrePoint::tangent() const { return {std::cos(heading), std::sin(heading)}; }
Eigen::Vector2d CentrePoint::left_normal() const { return {-std::sin(heading), std::cos(heading)}; }

Route::Route(Scenario scenario) : scenario_(std::move(scenario)) {
  if (scenario_.primitives.empty()) throw InputError(scenario_.source, "segments", "[]", "route has no segments");
  // Heading is continuous along the route, from a start in [-pi, pi]: a primitive's
  // own start pose (OpenDRIVE's, each road's hdg) is moved by whole turns to meet the
  // one before (route.csv jumped 0 -> 12.565 rad on a circular road). Headings that
  // need no turn are kept bit for bit.
  const auto whole_turns_towards = [](double heading, double reference) {
    const double turns = std::round((heading - reference) / core::kTwoPi);
    return turns == 0.0 ? heading : heading - turns * core::kTwoPi;
  };
  Pose2 pose = scenario_.start;
  pose.heading = whole_turns_towards(pose.heading, 0.0);
  for (const Primitive& p : scenario_.primitives) {
    if (p.start) {
      const Pose2 reached = pose;
      pose = *p.start;
      pose.heading = whole_turns_towards(pose.heading, starts_.empty() ? 0.0 : reached.heading);
      if (!starts_.empty()) check_join(reached, pose, p);
    }
    starts_.push_back(length_);
    poses_.push_back(pose);
    pose = internal::advance(pose, p.curvature, rate_of(p), p.length);
    length_ += p.length;
  }

  const std::string& src = scenario_.source;
  // As parse_scenario checks JSON roads, for every road.
  if (!(length_ <= core::kMaxRouteLength))
    throw InputError(src, "length", number_text(length_), "route is longer than 1000 km");
  if (!(scenario_.station_spacing > 0.0) || length_ / scenario_.station_spacing > core::kMaxStations)
    throw InputError(src, "station_spacing", number_text(scenario_.station_spacing), "gives more than 200000 stations");
  for (const Primitive& p : scenario_.primitives)  // also catches a vehicle width set after parsing
    if (p.lane_width < scenario_.vehicle_width + 2.0 * scenario_.safety_margin)
      throw InputError(src, "vehicle_width", number_text(scenario_.vehicle_width),
                       "with safety_margin " + number_text(scenario_.safety_margin) + " m does not fit the " +
                           number_text(p.lane_width) + " m lane" + (p.label.empty() ? "" : " (" + p.label + ")"));
  auto check_speed = [&](const char* field, double v, double s) {
    if (v < v_min_at(s) || v > v_max_at(s))
      throw InputError(src, field, number_text(v * 3.6),
                       "outside the speed bounds [" + number_text(v_min_at(s) * 3.6) + ", " +
                           number_text(v_max_at(s) * 3.6) + "] km/h at s = " + number_text(s) + " m");
  };
  check_speed("initial_speed_kmh", scenario_.initial_speed, 0.0);
  if (scenario_.final_speed) check_speed("final_speed_kmh", *scenario_.final_speed, length_);
  if (scenario_.initial_offset > y_max_at(0.0) || scenario_.initial_offset < y_min_at(0.0))
    throw InputError(src, "initial_offset", number_text(scenario_.initial_offset),
                     "outside the lateral bounds +-" + number_text(own_bound(0.0)) + " m at the start");

  const std::size_t intervals =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(length_ / scenario_.station_spacing)));
  stations_.reserve(intervals + 1);
  for (std::size_t k = 0; k <= intervals; ++k)
    stations_.push_back(
        make_station(k == intervals ? length_ : length_ * static_cast<double>(k) / static_cast<double>(intervals)));
}

void Route::check_join(const Pose2& reached, const Pose2& start, const Primitive& p) const {
  const double gap = std::hypot(start.x - reached.x, start.y - reached.y),
               turn = std::abs(start.heading - reached.heading);
  if (gap <= kMaxJoinGap + 1e-6 && turn <= kMaxJoinTurn) return;
  const std::string where = p.label.empty() ? "segment " + std::to_string(p.segment_index) : p.label;
  throw InputError(scenario_.source, where, gap > kMaxJoinGap ? number_text(gap) + " m" : number_text(turn) + " rad",
                   std::string("the route would jump here: it reaches this piece ") +
                       (gap > kMaxJoinGap ? "that far from its start (at most " + number_text(kMaxJoinGap) + " m)"
                                          : "turned that far from its start heading (at most " +
                                                number_text(kMaxJoinTurn) + " rad)"));
}

std::size_t Route::primitive_at(double s) const {
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), s);
  return it == starts_.begin() ? 0 : static_cast<std::size_t>(it - starts_.begin()) - 1;
}

CentrePoint Route::at(double s) const {
  s = std::clamp(s, 0.0, length_);
  const std::size_t i = primitive_at(s);
  const Primitive& p = scenario_.primitives[i];
  const double u = s - starts_[i], rate = rate_of(p);
  const Pose2 pose = internal::advance(poses_[i], p.curvature, rate, u);
  return {pose.x, pose.y, pose.heading, p.curvature + rate * u};
}

Route::SurfacePoint surface_at(const std::vector<SurfaceKnot>& knots, double s, double offset) {
  if (knots.empty()) return {};
  const auto [z, bank] = hermite(knots, s);
  const double tan_bank = std::tan(bank.value);
  Route::SurfacePoint out;
  out.z = z.value + offset * tan_bank;
  out.dz_ds = z.slope + offset * bank.slope * (1.0 + tan_bank * tan_bank);
  out.dz_doffset = tan_bank;
  out.grade = z.slope;
  out.bank = bank.value;
  return out;
}

Route::SurfacePoint Route::surface_at(double s, double offset) const {
  return scenarios::surface_at(scenario_.surface, s, offset);
}

double Route::lane_width_at(double s) const {
  // Where two widths meet, blend linearly over the taper length centred on the
  // joint (at most half of either neighbour), so bounds never jump.
  const auto& prims = scenario_.primitives;
  const std::size_t i = primitive_at(s);
  const double width = prims[i].lane_width;
  auto blend = [&](std::size_t before, std::size_t after) {
    const double joint = starts_[after];
    const double half =
        std::min({scenario_.lane_taper_length / 2.0, prims[before].length / 2.0, prims[after].length / 2.0});
    if (half <= 0.0 || std::abs(s - joint) >= half) return width;
    const double u = (s - (joint - half)) / (2.0 * half);
    return (1.0 - u) * prims[before].lane_width + u * prims[after].lane_width;
  };
  if (i > 0 && s - starts_[i] < prims[i].length / 2.0) return blend(i - 1, i);
  if (i + 1 < prims.size() && s - starts_[i] >= prims[i].length / 2.0) return blend(i, i + 1);
  return width;
}

double Route::y_max_at(double s) const { return own_bound(s) + widening_at(s, 1.0); }
double Route::y_min_at(double s) const { return -own_bound(s) - widening_at(s, -1.0); }

double Route::widening_at(double s, double side) const { return std::max(0.0, opening_at(s, side) - own_bound(s)); }

double Route::own_bound(double s) const {
  return lane_width_at(s) / 2.0 - scenario_.vehicle_width / 2.0 - scenario_.safety_margin;
}

// The bound on `side` (+1 left, -1 right) at s that the start opens: from the initial offset
// to 0 over start_opening, with zero slope at both ends (smoothstep), so the car may start parallel.
double Route::opening_at(double s, double side) const {
  const double offset = side * scenario_.initial_offset, opening = scenario_.start_opening;
  if (opening <= 0.0 || offset <= 0.0 || s >= opening) return 0.0;
  const double u = s / opening;
  return offset * (1.0 - u * u * (3.0 - 2.0 * u));
}

double Route::v_max_at(double s) const {
  double v = scenario_.primitives[primitive_at(s)].v_max.value_or(scenario_.v_max);
  for (const SpeedRange& r : scenario_.speed_ranges)
    if (r.v_max && s >= r.from && s <= r.to) v = *r.v_max;  // later ranges win
  return v;
}

double Route::v_min_at(double s) const {
  double v = scenario_.v_min;
  for (const SpeedRange& r : scenario_.speed_ranges)
    if (r.v_min && s >= r.from && s <= r.to) v = *r.v_min;
  return std::min(v, v_max_at(s));
}

Station Route::make_station(double s) const {
  Station st;
  st.s = s;
  st.centre = at(s);
  st.y_max = y_max_at(s);
  st.y_min = y_min_at(s);
  st.v_min = v_min_at(s);
  st.v_max = v_max_at(s);
  return st;
}

Eigen::Vector2d Route::waypoint(std::size_t k, double offset) const {
  const CentrePoint& c = stations_.at(k).centre;
  return c.position() + offset * c.left_normal();
}

RouteSummary Route::summary() const {
  RouteSummary out;
  out.length = length_;
  out.roundabouts = scenario_.roundabouts;
  out.stations = stations_.size();
  out.min_radius = std::numeric_limits<double>::infinity();

  // A turn is a maximal run of adjacent curved primitives (arcs, clothoids)
  // turning the same way whose total angle is at least min_turn_angle; lines,
  // near-straight pieces and direction reversals end a run.
  const auto& prims = scenario_.primitives;
  constexpr double kStraight = 1e-5;  // 1/m: a radius beyond 100 km counts as straight
  auto direction = [&](std::size_t i) {
    const double mean = 0.5 * (prims[i].curvature + end_curvature(prims[i]));
    return prims[i].kind == Primitive::Kind::line || std::abs(mean) < kStraight ? 0 : (mean > 0.0 ? 1 : -1);
  };
  for (std::size_t i = 0; i < prims.size();) {
    const int dir = direction(i);
    if (dir == 0) {
      ++i;
      continue;
    }
    Turn turn;
    turn.s_begin = starts_[i];
    turn.min_radius = std::numeric_limits<double>::infinity();
    std::size_t j = i;
    for (; j < prims.size() && direction(j) == dir; ++j) {
      turn.angle += 0.5 * (prims[j].curvature + end_curvature(prims[j])) * prims[j].length;
      const double k = std::max(std::abs(prims[j].curvature), std::abs(end_curvature(prims[j])));
      turn.min_radius = std::min(turn.min_radius, 1.0 / k);
    }
    turn.s_end = starts_[j - 1] + prims[j - 1].length;
    out.min_radius = std::min(out.min_radius, turn.min_radius);
    if (std::abs(turn.angle) >= min_turn_angle) {
      (dir > 0 ? out.left_turns : out.right_turns)++;
      out.turns.push_back(turn);
    }
    i = j;
  }

  // Speed bands: cut the route where a primitive or a speed range starts or
  // ends, evaluate each piece at its middle, merge equal neighbours.
  std::vector<double> cuts = starts_;
  for (const SpeedRange& r : scenario_.speed_ranges) cuts.insert(cuts.end(), {r.from, std::min(r.to, length_)});
  cuts.push_back(length_);
  std::sort(cuts.begin(), cuts.end());
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    if (cuts[i + 1] - cuts[i] < 1e-9) continue;
    const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
    const double v_min = v_min_at(mid), v_max = v_max_at(mid);
    if (!out.speed_bands.empty() && out.speed_bands.back().v_min == v_min && out.speed_bands.back().v_max == v_max)
      out.speed_bands.back().to = cuts[i + 1];
    else
      out.speed_bands.push_back({cuts[i], cuts[i + 1], v_min, v_max});
  }
  return out;
}

std::string brief_report(const Route& route) {
  std::ostringstream out;
  const RouteSummary s = route.summary();
  const Scenario& sc = route.scenario();
  out << "scenario      " << sc.name << "\n";
  if (!sc.description.empty()) out << "              " << sc.description << "\n";
  out << "length        " << core::fixed(s.length, 1) << " m\n"
      << "stations      " << s.stations << " (spacing " << core::fixed(s.length / double(s.stations - 1), 3) << " m)\n"
      << "turns         " << s.left_turns + s.right_turns << " (" << s.left_turns << " left, " << s.right_turns
      << " right)\n"
      << "roundabouts   " << s.roundabouts << "\n"
      << "min radius    " << (std::isfinite(s.min_radius) ? core::fixed(s.min_radius, 1) + " m" : "none (straight)")
      << "\n"
      << "speed bounds  ";
  for (std::size_t i = 0; i < s.speed_bands.size(); ++i) {
    const auto& b = s.speed_bands[i];
    out << (i ? "              " : "") << core::fixed(b.from, 1) << "-" << core::fixed(b.to, 1)
        << " m: " << core::fixed(b.v_min * 3.6, 0) << "-" << core::fixed(b.v_max * 3.6, 0) << " km/h\n";
  }
  out << "initial speed " << core::fixed(sc.initial_speed * 3.6, 1) << " km/h, final speed "
      << (sc.final_speed ? core::fixed(*sc.final_speed * 3.6, 1) + " km/h" : "free") << "\n";
  if (const auto& f = sc.map_frame) {
    const Pose2 start = f->to_map({route.stations().front().centre.x, route.stations().front().centre.y, 0.0});
    out << "map frame     start at x " << core::fixed(start.x, 3) << ", y " << core::fixed(start.y, 3)
        << " m in the georeferenced frame (header offset; route.json)\n";
    if (!f->geo_reference.empty()) out << "geoReference  " << core::printable(f->geo_reference) << "\n";
  }
  return out.str();
}

}  // namespace calmride::scenarios
