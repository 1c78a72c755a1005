// Evaluating an OpenDRIVE road at s: the reference line (lines, arcs and
// clothoids by clothoid.hpp; poly3 and paramPoly3 mapped to arc length), lane
// edges from laneOffset + widths (or borders) and the surface height.
#include "calmride/scenarios/opendrive.hpp"

#include "clothoid.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::scenarios::opendrive {

SProfile Poly3::at(double s) const {
  const double u = s - s0;
  return {a + u * (b + u * (c + u * d)), b + u * (2.0 * c + 3.0 * d * u), 2.0 * c + 6.0 * d * u};
}

SProfile profile_at(const std::vector<Poly3>& pieces, double s, bool after) {
  if (pieces.empty()) return {};
  const auto starts_after = [](double x, const Poly3& p) { return x < p.s0; };  // upper_bound: s0 > s
  const auto starts_from = [](const Poly3& p, double x) { return p.s0 < x; };   // lower_bound: s0 >= s
  const auto it = after ? std::upper_bound(pieces.begin(), pieces.end(), s, starts_after)
                        : std::lower_bound(pieces.begin(), pieces.end(), s, starts_from);
  return (it == pieces.begin() ? pieces.front() : *(it - 1)).at(s);
}

void LaneSection::index_lanes() {
  by_id.resize(lanes.size());
  for (std::size_t i = 0; i < lanes.size(); ++i) by_id[i] = i;
  std::stable_sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return lanes[a].id < lanes[b].id; });
}

const Lane* LaneSection::lane(int id) const {
  if (by_id.size() != lanes.size()) {  // not indexed
    for (const Lane& l : lanes)
      if (l.id == id) return &l;
    return nullptr;
  }
  const auto it =
      std::lower_bound(by_id.begin(), by_id.end(), id, [&](std::size_t i, int value) { return lanes[i].id < value; });
  return it != by_id.end() && lanes[*it].id == id ? &lanes[*it] : nullptr;
}

const LaneSection& Road::section_at(double s) const {
  const auto it =
      std::upper_bound(sections.begin(), sections.end(), s, [](double x, const LaneSection& l) { return x < l.s; });
  return it == sections.begin() ? sections.front() : *(it - 1);
}

namespace {

// Parameter p of a parametric cubic at arc length `u` from its start, the arc
// length scaled so the geometry's end (p_end) lands at its stated length.
double parameter_at(const Geometry& g, double u) {
  const auto speed = [&](double p) { return std::hypot(g.u.at(p).d1, g.v.at(p).d1); };
  const std::vector<double>& table = g.arc_lengths;
  const double target = std::clamp(u / g.length, 0.0, 1.0) * table.back();
  const std::size_t n = table.size() - 1;
  const auto it = std::upper_bound(table.begin(), table.end(), target);
  const std::size_t i =
      std::min<std::size_t>(n - 1, it == table.begin() ? 0 : static_cast<std::size_t>(it - table.begin()) - 1);
  const double p0 = g.p_end * static_cast<double>(i) / static_cast<double>(n);
  const double span = table[i + 1] - table[i];
  double p = p0 + (span > 0.0 ? (target - table[i]) / span : 0.0) * g.p_end / static_cast<double>(n);
  for (int it_newton = 0; it_newton < 8; ++it_newton) {  // Newton on the arc length from the table point
    const double step = (table[i] + internal::gauss_legendre(speed, p0, p, 1) - target) / speed(p);
    p -= step;
    if (std::abs(step) < 1e-13 * std::max(1.0, g.p_end)) break;
  }
  return p;
}

ReferencePoint parametric_point(const Geometry& g, double u) {
  const double p = parameter_at(g, u);
  const SProfile a = g.u.at(p), b = g.v.at(p);
  const double c = std::cos(g.heading), s = std::sin(g.heading);
  ReferencePoint r;
  r.x = g.x + c * a.v - s * b.v;
  r.y = g.y + s * a.v + c * b.v;
  r.heading = g.heading + std::atan2(b.d1, a.d1);
  const double speed2 = a.d1 * a.d1 + b.d1 * b.d1;
  r.curvature = (a.d1 * b.d2 - b.d1 * a.d2) / (speed2 * std::sqrt(speed2));
  return r;
}

}  // namespace

ReferencePoint reference_at(const Road& road, double s, bool after) {
  s = std::clamp(s, 0.0, road.length);
  const auto& gs = road.geometries;
  auto it = after ? std::upper_bound(gs.begin(), gs.end(), s, [](double x, const Geometry& g) { return x < g.s; })
                  : std::lower_bound(gs.begin(), gs.end(), s, [](const Geometry& g, double x) { return g.s < x; });
  const Geometry& g = it == gs.begin() ? gs.front() : *(it - 1);
  const double u = std::clamp(s - g.s, 0.0, g.length);
  ReferencePoint r;
  if (g.kind == Geometry::Kind::poly3 || g.kind == Geometry::Kind::param_poly3) {
    r = parametric_point(g, u);
    // Curvature rate by a central difference inside the geometry (m).
    const double h = std::min(1e-3, 0.25 * g.length);
    const double lo = std::max(0.0, u - h), hi = std::min(g.length, u + h);
    r.curvature_rate = (parametric_point(g, hi).curvature - parametric_point(g, lo).curvature) / (hi - lo);
    return r;
  }
  const double rate = g.kind == Geometry::Kind::spiral ? (g.curvature_end - g.curvature) / g.length : 0.0;
  const Pose2 pose = internal::advance({g.x, g.y, g.heading}, g.curvature, rate, u);
  return {pose.x, pose.y, pose.heading, g.curvature + rate * u, rate};
}

SProfile LaneEdges::centre() const {
  return {0.5 * (inner.v + outer.v), 0.5 * (inner.d1 + outer.d1), 0.5 * (inner.d2 + outer.d2)};
}

namespace {

// The outer edge of `lane` (on `side`, +1 left, -1 right) at s from its inner edge;
// null: a gap in the numbering, of zero width.
SProfile outer_edge(const Lane* lane, const SProfile& inner, int side, double s, bool after) {
  if (lane && !lane->width.empty()) {
    const SProfile w = profile_at(lane->width, s, after);
    return {inner.v + side * w.v, inner.d1 + side * w.d1, inner.d2 + side * w.d2};
  }
  if (lane && !lane->border.empty()) return profile_at(lane->border, s, after);
  return inner;
}

}  // namespace

LaneEdges lane_edges(const Road& road, const LaneSection& section, int lane_id, double s, bool after) {
  const int side = lane_id > 0 ? 1 : -1;
  LaneEdges e;
  e.outer = profile_at(road.lane_offset, s, after);  // the centre lane
  for (int id = side; id * side <= lane_id * side; id += side) {
    e.inner = e.outer;
    e.outer = outer_edge(section.lane(id), e.inner, side, s, after);
  }
  return e;
}

std::vector<LaneEdges> all_lane_edges(const Road& road, const LaneSection& section, double s) {
  std::vector<LaneEdges> out(section.lanes.size());
  int outermost[2] = {0, 0};  // right, left
  for (const Lane& l : section.lanes) {
    if (l.id > 0) outermost[1] = std::max(outermost[1], l.id);
    if (l.id < 0) outermost[0] = std::min(outermost[0], l.id);
  }
  const SProfile centre = profile_at(road.lane_offset, s);
  for (const int side : {-1, 1}) {
    SProfile outer = centre;
    for (int id = side; id * side <= outermost[side > 0] * side; id += side) {
      const Lane* lane = section.lane(id);
      const SProfile inner = outer;
      outer = outer_edge(lane, inner, side, s, true);
      if (lane) out[static_cast<std::size_t>(lane - section.lanes.data())] = {inner, outer};
    }
  }
  // As lane_edges has them: a repeated id the edges of its first lane, id 0 none but the centre's.
  for (std::size_t k = 0; k < out.size(); ++k) {
    const int id = section.lanes[k].id;
    if (id == 0)
      out[k] = {SProfile{}, centre};
    else if (const Lane* first = section.lane(id); first != &section.lanes[k])
      out[k] = out[static_cast<std::size_t>(first - section.lanes.data())];
  }
  return out;
}

double surface_height(const Road& road, double s, double t) {
  return profile_at(road.elevation, s).v + t * std::tan(profile_at(road.superelevation, s).v);
}

}  // namespace calmride::scenarios::opendrive
