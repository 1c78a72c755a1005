// From an OpenDRIVE network, a chain of roads and a lane to a calmride
// scenario: the lane's centre sampled into clothoid pieces that start at the
// exact lane-centre pose, its widths and speed limits, the surface (height of
// the lane centre, bank) and every lane of the roads on the route for drawing.
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/route.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "clothoid.hpp"
#include "lane_transition.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace calmride::scenarios::opendrive {
namespace {

constexpr double kMaxPiece = 2.0;            // m of road between samples of the lane centre
constexpr double kMaxPieceTurn = 0.05;       // rad of heading change per piece
constexpr double kDrawStep = 2.0;            // m between cross-sections of drawn lanes
constexpr double kMaxLinkGap = kMaxJoinGap;  // m: linked roads' lane centres farther apart do not join
constexpr double kMaxPieces = 1e5;           // per stretch between records: beyond, the geometry is implausible
constexpr double kMaxPieceMiss = 1e-3;       // m and rad: how far a piece's clothoid end may miss the lane centre
constexpr int kMaxSplits = 8;                // halvings of a piece that misses it (2 m -> 7.8 mm)

// One road of the route, driven forward (+s, right-hand lanes) or backward.
struct Leg {
  const Road* road = nullptr;
  int lane = 0;  // in the section where the leg enters the road
  bool forward = true;
};

// The lane centre at road station s: pose in the direction of travel, curvature
// and the ratio of lane-centre arc length to reference-line arc length.
struct LanePoint {
  Pose2 pose;
  double curvature = 0.0, stretch = 1.0;
  double along = 1.0;  // 1 - t k: <= 0 where the lane centre is beyond the reference line's centre of curvature
  SProfile t;          // lateral position of the lane centre
};

using internal::LaneTransition;

// The route's lateral position of the lane centre: the file's, plus the smooth
// transitions over its steps.
SProfile route_t(const Road& road, const LaneSection& section, int lane, const std::vector<LaneTransition>& steps,
                 double s, bool after) {
  const SProfile t = lane_edges(road, section, lane, s, after).centre();
  if (steps.empty()) return t;
  const SProfile c = internal::correction(steps, s, after);
  return {t.v + c.v, t.d1 + c.d1, t.d2 + c.d2};
}

LanePoint lane_point(const Road& road, const LaneSection& section, int lane, const std::vector<LaneTransition>& steps,
                     double s, bool after, bool forward) {
  const ReferencePoint r = reference_at(road, s, after);
  const SProfile t = route_t(road, section, lane, steps, s, after);
  // The offset curve c = r + t n: c' = A T + B n, c'' = (-2 B k - t k') T + (k A + t'') n.
  const double a = 1.0 - t.v * r.curvature, b = t.d1;
  const double speed2 = a * a + b * b;
  LanePoint p;
  p.t = t;
  p.along = a;
  p.stretch = std::sqrt(speed2);
  p.curvature =
      (a * (r.curvature * a + t.d2) - b * (-2.0 * b * r.curvature - t.v * r.curvature_rate)) / (speed2 * p.stretch);
  p.pose = {r.x - t.v * std::sin(r.heading), r.y + t.v * std::cos(r.heading), r.heading + std::atan2(b, a)};
  if (!forward) {
    p.pose.heading += core::kPi;
    p.curvature = -p.curvature;
  }
  return p;
}

double stretch_at(const Road& road, const LaneSection& section, int lane, const std::vector<LaneTransition>& steps,
                  double s) {
  const ReferencePoint r = reference_at(road, s);
  const SProfile t = route_t(road, section, lane, steps, s, true);
  return std::hypot(1.0 - t.v * r.curvature, t.d1);
}

// The record in force at s: the last starting at or before it (records sorted by s0).
std::optional<double> speed_at(const std::vector<SpeedRecord>& records, double s) {
  const auto after = std::upper_bound(records.begin(), records.end(), s + 1e-9,
                                      [](double x, const SpeedRecord& r) { return x < r.s0; });
  if (after == records.begin()) return std::nullopt;
  const SpeedRecord& r = *std::prev(after);
  return r.v_max > 0.0 ? std::optional<double>(r.v_max) : std::nullopt;
}

// Appends to `cuts` every key(e) of `sorted` (ascending by key) strictly inside (from, to):
// a binary search, so that a section does not scan every record of its road.
template <class T, class Key>
void add_inside(const std::vector<T>& sorted, Key key, double from, double to, std::vector<double>& cuts) {
  auto it = std::upper_bound(sorted.begin(), sorted.end(), from, [&](double x, const T& e) { return x < key(e); });
  for (; it != sorted.end() && key(*it) < to; ++it) cuts.push_back(key(*it));
}

bool has_surface(const Road& road) {
  auto nonzero = [](const std::vector<Poly3>& ps) {
    return std::any_of(ps.begin(), ps.end(),
                       [](const Poly3& p) { return p.a != 0.0 || p.b != 0.0 || p.c != 0.0 || p.d != 0.0; });
  };
  return nonzero(road.elevation) || nonzero(road.superelevation);
}

std::string lane_name(const Road& road, int lane) {
  return "road[id=" + road.id + "]/lane[id=" + std::to_string(lane) + "]";
}

// The lane's width the route can use: all of it about the lane's centre, less on a
// transition's shifted centre (symmetric bounds about `centre` within the edges).
double usable_width(const LaneEdges& e, double centre) {
  const double lo = std::min(e.inner.v, e.outer.v), hi = std::max(e.inner.v, e.outer.v);
  if (centre == e.centre().v) return hi - lo;
  return std::max(0.0, 2.0 * std::min(centre - lo, hi - centre));
}

class Importer {
 public:
  Importer(const Network& net, const RoadSelection& selection) : net_(net), selection_(selection) {}

  void run(Scenario& into) {
    chain();
    surface_ = std::any_of(legs_.begin(), legs_.end(), [](const Leg& l) { return has_surface(*l.road); });
    for (const Leg& leg : legs_) sample(leg, into);
    if (into.primitives.empty()) fail("road", legs_.front().road->id, "gives an empty route");
    into.start = *into.primitives.front().start;
    if (surface_) add_knot(into, last_point_, last_leg_, last_s_, !last_leg_.forward);  // the end of the last piece
    for (const Leg& leg : legs_) draw(leg, into);
    if (into.description.empty()) {
      std::string roads;
      for (const Leg& leg : legs_) roads += (roads.empty() ? "" : ", ") + leg.road->id;
      into.description =
          "OpenDRIVE " + net_.source + ": roads " + roads + ", lane " + std::to_string(legs_.front().lane);
    }
    const Header& h = net_.header;
    if (!h.geo_reference.empty() || h.has_offset())
      into.map_frame = Scenario::MapFrame{h.geo_reference, h.offset_x, h.offset_y, h.offset_z, h.offset_heading};
    if (!notes_.empty()) {
      std::string steps;
      for (const std::string& n : notes_) steps += (steps.empty() ? "" : "; ") + n;
      into.description += "; lane centre steps smoothed: " + steps;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& element, const std::string& value, const std::string& problem) const {
    throw InputError(net_.source, element, value, problem);
  }

  // For messages about a lane met further along: the lane the route started in, which
  // lane links may have renumbered on the way.
  std::string asked() const {
    const Leg& first = legs_.front();
    return "; the route started in lane " + std::to_string(first.lane) + " of road " + first.road->id +
           (selection_.lane ? " (--lane)" : " (its first right-hand driving lane)");
  }

  [[noreturn]] void fail_narrow(const Road& r, int lane, double s, double width, double needed) const {
    fail(lane_name(r, lane) + " at s=" + number_text(std::round(s * 100.0) / 100.0),
         "width " + number_text(width) + " m",
         "the lane is narrower than vehicle_width + 2 * safety_margin = " + number_text(needed) + " m");
  }

  const Road& road(const std::string& id, const std::string& element) const {
    const Road* r = net_.find_road(id);
    if (!r) fail(element, id, "refers to a road the file does not have");
    return usable(*r);
  }

  // The road, unless it could not be read: then its problem, now that the route needs it.
  static const Road& usable(const Road& r) {
    if (const auto& p = r.problem)
      throw InputError(p->source(), p->field(), p->value(), p->problem() + " (the route needs road " + r.id + ")");
    return r;
  }

  // The chain of legs: the listed roads (connecting roads of junctions in
  // between may be left out), or successors while they are unambiguous.
  void chain() {
    const Road& first = selection_.roads.empty() ? usable(net_.roads.front()) : road(selection_.roads.front(), "road");
    int lane = 0;
    if (selection_.lane) {
      lane = *selection_.lane;
      if (lane == 0) fail("lane", "0", "the centre lane has no width; pick a lane id left (> 0) or right (< 0)");
      // A lane left of the reference line is driven against s: it starts in the last section.
      const bool backward = lane > 0;
      if (!(backward ? first.sections.back() : first.sections.front()).lane(lane))
        fail("lane", std::to_string(lane),
             "is not a lane of road " + first.id + "'s " + (backward ? "last" : "first") +
                 " lane section, where the route " + (backward ? "(driven against s, as left lanes are) " : "") +
                 "starts");
    } else {
      for (const Lane& l : first.sections.front().lanes)
        if (l.id < 0 && l.type == "driving" && (lane == 0 || l.id > lane)) lane = l.id;
      if (lane == 0) fail("road[id=" + first.id + "]", "", "has no right-hand driving lane; pick one with --lane");
    }
    const bool forward = lane < 0;
    legs_.push_back({&first, lane, forward});
    std::set<std::string> visited{first.id};
    std::size_t listed = 1;
    double length = first.length;
    if (length > core::kMaxRouteLength)
      fail("road[id=" + first.id + "]@length", number_text(length), "the route would be longer than 1000 km");
    while (true) {
      if (!selection_.roads.empty() && listed == selection_.roads.size()) break;
      const std::vector<Leg> next = successors(legs_.back());
      if (selection_.roads.empty()) {
        if (next.size() != 1 || visited.count(next.front().road->id)) break;
        legs_.push_back(next.front());
      } else {
        const std::string& target = selection_.roads[listed];
        road(target, "road");
        const Leg* pick = nullptr;
        for (const Leg& n : next)
          if (n.road->id == target) pick = &n;
        if (!pick)  // through a junction's connecting road
          for (const Leg& n : next)
            if (n.road->in_junction())
              for (const Leg& after : successors(n))
                if (after.road->id == target) pick = &n;
        if (!pick) {
          std::string ids;
          for (const Leg& n : next) ids += (ids.empty() ? "" : ", ") + n.road->id;
          fail("road", target,
               "does not follow road " + legs_.back().road->id + " in lane " + std::to_string(last_lane(legs_.back())) +
                   " (it leads to " + (ids.empty() ? std::string("nothing") : ids) + ")" + asked());
        }
        legs_.push_back(*pick);
        if (pick->road->id == target) ++listed;
      }
      visited.insert(legs_.back().road->id);
      length += legs_.back().road->length;
      if (length > core::kMaxRouteLength) fail("road", legs_.back().road->id, "the route grows longer than 1000 km");
    }
  }

  // Sections of a leg in the order of travel, with the lane id in each.
  std::vector<std::pair<const LaneSection*, int>> sections(const Leg& leg) const {
    const auto& secs = leg.road->sections;
    std::vector<std::pair<const LaneSection*, int>> out;
    int lane = leg.lane;
    for (std::size_t k = 0; k < secs.size(); ++k) {
      const LaneSection& sec = secs[leg.forward ? k : secs.size() - 1 - k];
      if (!sec.lane(lane))
        fail(lane_name(*leg.road, lane), "s=" + number_text(sec.s),
             "the lane does not continue into this lane section" + asked());
      out.emplace_back(&sec, lane);
      const Lane& l = *sec.lane(lane);
      const std::optional<int> link = leg.forward ? l.successor : l.predecessor;
      if (link) lane = *link;
    }
    return out;
  }

  // The leg's lane where it leaves its road (its id in the road's last section driven).
  int last_lane(const Leg& leg) const { return sections(leg).back().second; }

  // The lane the next road continues: last_lane's link, when it has one.
  int exit_lane(const Leg& leg) const {
    const auto secs = sections(leg);
    const Lane& l = *secs.back().first->lane(secs.back().second);
    const std::optional<int> link = leg.forward ? l.successor : l.predecessor;
    return link.value_or(secs.back().second);
  }

  std::vector<Leg> successors(const Leg& leg) const {
    const Road& r = *leg.road;
    const Link& link = leg.forward ? r.successor : r.predecessor;
    const int lane = exit_lane(leg);
    std::vector<Leg> out;
    const std::string element = "road[id=" + r.id + "]/link/" + (leg.forward ? "successor" : "predecessor");
    if (link.type == Link::Type::road) {
      const Road& next = road(link.id, element);
      const bool forward = !link.contact_end;
      const LaneSection& entry = forward ? next.sections.front() : next.sections.back();
      if (!entry.lane(lane))
        fail(element, link.id,
             "road " + link.id + " has no lane " + std::to_string(lane) + " to continue lane " + std::to_string(lane) +
                 " of road " + r.id + asked());
      if ((lane < 0) != forward) return out;  // the linked lane runs the other way
      out.push_back({&next, lane, forward});
    } else if (link.type == Link::Type::junction) {
      const Junction* j = net_.find_junction(link.id);
      if (!j) fail(element, link.id, "refers to a junction the file does not have");
      std::string problem;  // of a connection from this road that cannot be followed
      for (const Connection& c : j->connections) {
        if (c.incoming != r.id) continue;
        if (!c.problem.empty()) {
          problem = c.problem;
          continue;
        }
        for (const auto& [from, to] : c.lane_links) {
          if (from != lane) continue;
          const Road& next = road(c.connecting, "junction[id=" + j->id + "]/connection[id=" + c.id + "]");
          const bool forward = !c.contact_end;
          if ((to < 0) != forward) continue;
          const LaneSection& entry = forward ? next.sections.front() : next.sections.back();
          if (!entry.lane(to))
            fail("junction[id=" + j->id + "]/connection[id=" + c.id + "]/laneLink", std::to_string(to),
                 "road " + next.id + " has no such lane");
          out.push_back({&next, to, forward});
        }
      }
      if (out.empty() && !problem.empty())
        throw InputError(net_.source, "", "", problem + " (the route from road " + r.id + " needs it)");
    }
    return out;
  }

  // Breakpoints of a section where some record starts, so no piece straddles one.
  std::vector<double> breakpoints(const Road& r, const LaneSection& sec, int lane) const {
    std::vector<double> cuts{sec.s, sec.end};
    const auto poly_start = [](const Poly3& p) { return p.s0; };
    const auto speed_start = [](const SpeedRecord& sp) { return sp.s0; };
    add_inside(
        r.geometries, [](const Geometry& g) { return g.s; }, sec.s, sec.end, cuts);
    for (const auto* ps : {&r.lane_offset, &r.elevation, &r.superelevation})
      add_inside(*ps, poly_start, sec.s, sec.end, cuts);
    add_inside(r.speed, speed_start, sec.s, sec.end, cuts);
    const int side = lane > 0 ? 1 : -1;
    for (int id = side; id * side <= lane * side; id += side)
      if (const Lane* l = sec.lane(id)) {
        for (const auto* ps : {&l->width, &l->border}) add_inside(*ps, poly_start, sec.s, sec.end, cuts);
        add_inside(l->speed, speed_start, sec.s, sec.end, cuts);
      }
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end(), [](double a, double b) { return b - a < 1e-6; }), cuts.end());
    return cuts;
  }

  // Steps of the lane centre (value or slope) inside a leg, where records or lane
  // sections start, each smoothed over the wider side of the step; refused, naming
  // the record, where neither side has the room or the width.
  std::vector<LaneTransition> steps(const Leg& leg, double needed) {
    const Road& r = *leg.road;
    auto secs = sections(leg);
    if (!leg.forward) std::reverse(secs.begin(), secs.end());  // in road order
    std::vector<LaneTransition> out;
    for (std::size_t k = 0; k < secs.size(); ++k) {
      const auto& [sec, lane] = secs[k];
      const std::vector<double> cuts = breakpoints(r, *sec, lane);
      for (std::size_t c = 1; c + 1 < cuts.size(); ++c)
        add_step(leg, *sec, lane, cuts[c], lane_edges(r, *sec, lane, cuts[c], false),
                 lane_edges(r, *sec, lane, cuts[c], true), needed, out);
      if (k + 1 == secs.size()) continue;
      const auto& [next, next_lane] = secs[k + 1];
      add_step(leg, *next, next_lane, next->s, lane_edges(r, *sec, lane, next->s, false),
               lane_edges(r, *next, next_lane, next->s, true), needed, out);
    }
    return out;
  }

  // lower, upper: the lane's edges at `at` on the sides s < at and s > at. The side
  // s > at takes the share `upper_share` of the step: a width step all on the wider
  // side (the narrower lane's centre lies inside the wider lane), a shift or a kink of
  // a lane as wide on both sides half on each (the least detour from the file's lane).
  void add_step(const Leg& leg, const LaneSection& sec, int lane, double at, const LaneEdges& lower,
                const LaneEdges& upper, double needed, std::vector<LaneTransition>& out) {
    const SProfile lo = lower.centre(), up = upper.centre();
    if (std::abs(up.v - lo.v) <= internal::kMinStep && std::abs(up.d1 - lo.d1) <= internal::kMinStep) return;
    const Road& r = *leg.road;
    const double w_lo = std::abs(lower.outer.v - lower.inner.v), w_up = std::abs(upper.outer.v - upper.inner.v);
    if (std::min(w_lo, w_up) < needed) fail_narrow(r, lane, at, std::min(w_lo, w_up), needed);  // it begins or ends
    const double preferred = std::abs(w_up - w_lo) > internal::kMinStep ? (w_up > w_lo ? 1.0 : 0.0) : 0.5;
    double longest = 0.0;
    for (const double upper_share : {preferred, 1.0 - preferred}) {
      const SProfile from_upper{upper_share * (lo.v - up.v), upper_share * (lo.d1 - up.d1), 0.0};
      const SProfile from_lower{(1.0 - upper_share) * (up.v - lo.v), (1.0 - upper_share) * (up.d1 - lo.d1), 0.0};
      const double meet = up.v + from_upper.v;  // where the route crosses the step
      std::vector<LaneTransition> halves;
      bool fits = usable_width(upper, meet) >= needed && usable_width(lower, meet) >= needed;
      for (const auto& [side, jump] : {std::pair{1, from_upper}, std::pair{-1, from_lower}}) {
        if (std::abs(jump.v) <= 0.5 * internal::kMinStep && std::abs(jump.d1) <= 0.5 * internal::kMinStep) continue;
        const double length = internal::transition_length(jump);
        longest = std::max(longest, length);
        fits = fits && length > 0.0 && (side > 0 ? at + length <= r.length : at - length >= 0.0);
        halves.push_back({at, length, side, jump});
      }
      if (!fits) continue;
      double from = at, to = at;
      for (const LaneTransition& t : halves) (t.side > 0 ? to : from) = at + t.side * t.length;
      const auto round = [](double x, double unit) { return number_text(std::round(x / unit) * unit); };
      std::string what;
      if (std::abs(up.v - lo.v) > internal::kMinStep) what = "step " + round(std::abs(up.v - lo.v), 1e-3) + " m";
      if (std::abs(up.d1 - lo.d1) > internal::kMinStep)
        what += (what.empty() ? "" : ", ") + std::string("kink ") + round(std::abs(up.d1 - lo.d1), 1e-3) + " rad";
      notes_.push_back("road " + r.id + " s=" + round(at, 0.01) + ": " + what + " over s = " + round(from, 0.1) + "-" +
                       round(to, 0.1));
      out.insert(out.end(), halves.begin(), halves.end());
      return;
    }
    fail(step_record(r, sec, lane, at), "t " + number_text(lo.v) + " -> " + number_text(up.v) + " m",
         "steps the centre of lane " + std::to_string(lane) +
             (longest > 0.0 ? "; no smooth transition (" + number_text(std::round(longest * 10.0) / 10.0) +
                                  " m) fits the road's length and keeps the car in the lane"
                            : "; no transition within " + number_text(internal::kMaxTransition) +
                                  " m smooths it (docs/SCENARIOS.md)"));
  }

  // The record whose start at `at` makes a step: laneOffset, a width or border of the
  // lane or one inside it, or else the lane section starting there.
  static std::string step_record(const Road& r, const LaneSection& sec, int lane, double at) {
    const auto starts = [&](const std::vector<Poly3>& ps) {
      return std::any_of(ps.begin(), ps.end(), [&](const Poly3& p) { return std::abs(p.s0 - at) < 1e-6; });
    };
    const std::string road = "road[id=" + r.id + "]";
    if (starts(r.lane_offset)) return road + "/lanes/laneOffset[s=" + number_text(at) + "]";
    const std::string section = road + "/lanes/laneSection[s=" + number_text(sec.s) + "]";
    const int side = lane > 0 ? 1 : -1;
    for (int id = side; id * side <= lane * side; id += side)
      if (const Lane* l = sec.lane(id))
        for (const auto& [records, tag] : {std::pair{&l->width, "width"}, std::pair{&l->border, "border"}})
          if (starts(*records))
            return section + "/lane[id=" + std::to_string(id) + "]/" + tag + "[sOffset=" + number_text(at - sec.s) +
                   "]";
    return section;
  }

  void sample(const Leg& leg, Scenario& into) {
    const Road& r = *leg.road;
    entering_ = !into.primitives.empty();
    steps_ = steps(leg, into.vehicle_width + 2.0 * into.safety_margin);
    for (const auto& [sec, lane] : sections(leg)) {
      std::vector<double> cuts = breakpoints(r, *sec, lane);
      if (!leg.forward) std::reverse(cuts.begin(), cuts.end());
      for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
        const double a = cuts[c], b = cuts[c + 1], span = std::abs(b - a);
        // Sub-divide by length and by turning (the reference curvature at the middle, with margin).
        const double k = std::abs(reference_at(r, 0.5 * (a + b)).curvature) + 1e-9;
        const double wanted = std::ceil(std::max(span / kMaxPiece, 1.5 * span * k / kMaxPieceTurn));
        if (!(wanted <= kMaxPieces))
          fail("road[id=" + r.id + "]", "s=" + number_text(std::min(a, b)),
               "needs more than 1e5 pieces between records (curvature " + number_text(k) + " 1/m)");
        const int n = std::max(1, static_cast<int>(wanted));
        for (int i = 0; i < n; ++i) piece(leg, *sec, lane, a + (b - a) * i / n, a + (b - a) * (i + 1) / n, into);
      }
    }
  }

  // The lane centre at s must be a curve (inside the reference line's centre of
  // curvature) that turns no tighter than half the lane's width.
  void check_lane_point(const LanePoint& p, const Road& r, const LaneSection& sec, int lane, double s,
                        bool after) const {
    const std::string where = lane_name(r, lane) + " at s=" + number_text(std::round(s * 100.0) / 100.0);
    if (!(p.along > 0.0))
      fail(where, "t = " + number_text(p.t.v) + " m",
           "the lane's centre is beyond the reference line's centre of curvature");
    const LaneEdges e = lane_edges(r, sec, lane, s, after);
    const double width = std::abs(e.outer.v - e.inner.v);
    if (!radius_fits_lane(p.curvature, width))
      fail(where, "radius " + number_text(1.0 / std::abs(p.curvature)) + " m",
           "the lane's centre turns tighter than half its width (" + number_text(width / 2.0) + " m)");
  }

  // One clothoid piece from the exact lane-centre pose at s0 towards s1, halved
  // (depth times at most) while the clothoid misses the exact pose at s1: where the
  // curvature is far from linear in s (a tight paramPoly3), its end would not be
  // where the next piece starts.
  void piece(const Leg& leg, const LaneSection& sec, int lane, double s0, double s1, Scenario& into, int depth = 0) {
    const Road& r = *leg.road;
    const bool fw = leg.forward;
    const LanePoint p0 = lane_point(r, sec, lane, steps_, s0, fw, fw),
                    p1 = lane_point(r, sec, lane, steps_, s1, !fw, fw);
    check_lane_point(p0, r, sec, lane, s0, fw);
    check_lane_point(p1, r, sec, lane, s1, !fw);
    const double lo = std::min(s0, s1), hi = std::max(s0, s1);
    const double length =
        internal::gauss_legendre([&](double s) { return stretch_at(r, sec, lane, steps_, s); }, lo, hi, 1);
    const Pose2 reached = internal::advance(p0.pose, p0.curvature, (p1.curvature - p0.curvature) / length, length);
    const double miss = std::hypot(reached.x - p1.pose.x, reached.y - p1.pose.y),
                 turn = std::abs(std::remainder(reached.heading - p1.pose.heading, core::kTwoPi));
    if ((miss > kMaxPieceMiss || turn > kMaxPieceMiss) && depth < kMaxSplits) {
      const double middle = 0.5 * (s0 + s1);
      piece(leg, sec, lane, s0, middle, into, depth + 1);
      piece(leg, sec, lane, middle, s1, into, depth + 1);
      return;
    }
    if (entering_) {  // linked roads must meet where the route crosses from one to the next
      entering_ = false;
      const double gap = std::hypot(p0.pose.x - last_point_.pose.x, p0.pose.y - last_point_.pose.y);
      if (gap > kMaxLinkGap)
        fail(lane_name(r, lane), number_text(gap) + " m",
             "does not start where lane " + std::to_string(last_lane_) + " of road " + last_leg_.road->id +
                 " ends (gap above " + number_text(kMaxLinkGap) + " m)");
    }
    const double mid = 0.5 * (s0 + s1);
    const LaneEdges e = lane_edges(r, sec, lane, mid);
    Primitive p;
    p.length = length;
    p.curvature = p0.curvature;
    p.curvature_end = p1.curvature;
    p.kind = std::abs(p0.curvature - p1.curvature) > 1e-12 ? Primitive::Kind::spiral
             : std::abs(p0.curvature) > 1e-12              ? Primitive::Kind::arc
                                                           : Primitive::Kind::line;
    if (p.kind == Primitive::Kind::arc) p.curvature_end = p.curvature;
    p.start = p0.pose;
    p.lane_width = usable_width(e, route_t(r, sec, lane, steps_, mid, true).v);
    if (!steps_.empty())  // a transition's centre moves within the piece: its narrowest of ends and middle
      for (const auto& [s, after] : {std::pair{s0, fw}, std::pair{s1, !fw}})
        p.lane_width = std::min(
            p.lane_width, usable_width(lane_edges(r, sec, lane, s, after), route_t(r, sec, lane, steps_, s, after).v));
    const Lane& l = *sec.lane(lane);
    p.v_max = l.speed.empty() ? speed_at(r.speed, mid) : speed_at(l.speed, mid);
    p.segment_index = static_cast<int>(into.primitives.size());
    p.label = lane_name(r, lane) + " at s = " + number_text(std::round(mid * 100.0) / 100.0);
    const double needed = into.vehicle_width + 2.0 * into.safety_margin;
    if (p.lane_width < needed) fail_narrow(r, lane, mid, p.lane_width, needed);
    if (surface_) add_knot(into, p0, leg, s0, fw);
    route_s_ += length;
    last_point_ = p1, last_leg_ = leg, last_s_ = s1, last_lane_ = lane;
    into.primitives.push_back(std::move(p));
  }

  // A surface knot at the current route station, from the road at station s.
  void add_knot(Scenario& into, const LanePoint& p, const Leg& leg, double s, bool after) {
    const Road& r = *leg.road;
    const SProfile z = profile_at(r.elevation, s, after), phi = profile_at(r.superelevation, s, after);
    const double tan_phi = std::tan(phi.v), sec2 = 1.0 + tan_phi * tan_phi;
    const double dz_ds_road = z.d1 + p.t.d1 * tan_phi + p.t.v * sec2 * phi.d1;
    const double dir = leg.forward ? 1.0 : -1.0;
    SurfaceKnot k;
    k.s = route_s_;
    k.z = z.v + p.t.v * tan_phi;
    k.grade = dir * dz_ds_road / p.stretch;
    k.bank = dir * phi.v;
    k.bank_rate = phi.d1 / p.stretch;
    if (!into.surface.empty() && k.s <= into.surface.back().s + 1e-9)
      into.surface.back() = k;  // a joint: the later road wins
    else
      into.surface.push_back(k);
  }

  // Every lane of the leg's road, as strips of edge points with their heights.
  void draw(const Leg& leg, Scenario& into) const {
    const Road& r = *leg.road;
    for (const auto& [sec, route_lane] : sections(leg)) {
      const int n = std::max(1, static_cast<int>(std::ceil((sec->end - sec->s) / kDrawStep)));
      std::vector<LaneStrip> strips(sec->lanes.size());
      for (std::size_t k = 0; k < strips.size(); ++k) {
        const Lane& lane = sec->lanes[k];
        strips[k].type = lane.type, strips[k].on_route = lane.id == route_lane;
        strips[k].id = "road " + r.id + " lane " + std::to_string(lane.id) + " s " + number_text(sec->s);
        strips[k].along = lane.id < 0;
        const double mid = 0.5 * (sec->s + sec->end);
        strips[k].v_max = lane.speed.empty() ? speed_at(r.speed, mid) : speed_at(lane.speed, mid);
      }
      for (int i = 0; i <= n; ++i) {
        const double s = sec->s + (sec->end - sec->s) * i / n;
        const ReferencePoint ref = reference_at(r, s, i < n);
        const std::vector<LaneEdges> edges = all_lane_edges(r, *sec, s);
        const Eigen::Vector2d normal(-std::sin(ref.heading), std::cos(ref.heading));
        for (std::size_t k = 0; k < strips.size(); ++k)
          for (const auto& [t, side] :
               {std::pair<double, std::vector<Eigen::Vector3d>*>{edges[k].inner.v, &strips[k].left},
                {edges[k].outer.v, &strips[k].right}}) {
            const Eigen::Vector2d xy = Eigen::Vector2d(ref.x, ref.y) + t * normal;
            side->emplace_back(xy.x(), xy.y(), surface_height(r, s, t));
          }
      }
      for (LaneStrip& strip : strips) into.lanes_drawn.push_back(std::move(strip));
    }
  }

  const Network& net_;
  const RoadSelection& selection_;
  std::vector<Leg> legs_;
  bool surface_ = false;
  double route_s_ = 0.0;
  LanePoint last_point_;
  Leg last_leg_;
  double last_s_ = 0.0;
  int last_lane_ = 0;
  bool entering_ = false;              // the next piece is the first of a road after another
  std::vector<LaneTransition> steps_;  // of the leg being sampled
  std::vector<std::string> notes_;     // one per smoothed step, for the description
};

}  // namespace

void import_route(const Network& network, const RoadSelection& selection, Scenario& into) {
  Importer(network, selection).run(into);
}

// Every text from the file is printed through core::printable: an attribute's &#27; or
// &#10; neither reaches the terminal as a control character nor starts a line.
std::string describe_roads(const Network& net) {
  using core::printable;
  std::ostringstream out;
  out << "file          " << printable(net.source) << " (OpenDRIVE " << net.header.rev_major << "."
      << net.header.rev_minor << ")\n";
  if (!net.header.name.empty()) out << "name          " << printable(net.header.name) << "\n";
  if (!net.header.geo_reference.empty()) out << "geoReference  " << printable(net.header.geo_reference) << "\n";
  const Header& h = net.header;
  if (h.has_offset())
    out << "offset        x " << number_text(h.offset_x) << " m, y " << number_text(h.offset_y) << " m, z "
        << number_text(h.offset_z) << " m, hdg " << number_text(h.offset_heading)
        << " rad (to the georeferenced frame; calmride simulates in the file's, see route.json)\n";
  out << "roads         " << net.roads.size() << ", junctions " << net.junctions.size() << "\n\n";
  out << "road        name                  length m  sections  lanes (first section: id type)                "
         "junction\n";
  for (const Road& r : net.roads) {
    if (r.problem) {
      out << printable(r.id) << "  cannot be used: " << printable(r.problem->what()) << "\n";
      continue;
    }
    std::string lanes;
    std::vector<const Lane*> sorted;
    for (const Lane& l : r.sections.front().lanes) sorted.push_back(&l);
    std::sort(sorted.begin(), sorted.end(), [](const Lane* a, const Lane* b) { return a->id > b->id; });
    for (const Lane* l : sorted)
      lanes += (lanes.empty() ? "" : ", ") + std::to_string(l->id) + " " + printable(l->type);
    auto pad = [](std::string text, std::size_t width) {
      if (text.size() < width) text.append(width - text.size(), ' ');
      return text + " ";
    };
    out << pad(printable(r.id), 11) << pad(r.name.empty() ? "-" : printable(r.name), 21)
        << pad(core::fixed(r.length, 1), 9) << pad(std::to_string(r.sections.size()), 9) << pad(lanes, 45)
        << (r.in_junction() ? printable(r.junction) : "-") << "\n";
  }
  return out.str();
}

}  // namespace calmride::scenarios::opendrive
