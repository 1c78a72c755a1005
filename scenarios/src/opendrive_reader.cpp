// Reading an OpenDRIVE file into the Network model, with pugixml. Every error
// names the file, the element (road id, geometry s, lane id) and the value.
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/route.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_file.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "clothoid.hpp"
#include "xml_load.hpp"

#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace calmride::scenarios::opendrive {
namespace {

// Geometries whose ends are farther apart than this do not join (m).
using scenarios::kMaxJoinGap;
// Arc-length table size for poly3 and paramPoly3 geometries.
constexpr int kArcTable = 33;
constexpr double kMaxCurvature = 10.0;  // 1/m; no road turns tighter than R 0.1 m

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& value, const std::string& problem) const {
    throw InputError(source_, element, value, problem);
  }

  double number(const pugi::xml_node& node, const char* name, const std::string& element) const {
    const pugi::xml_attribute a = node.attribute(name);
    if (!a) fail(element + "@" + name, "", "is missing");
    return parse_number(a.value(), element + "@" + name);
  }
  double number(const pugi::xml_node& node, const char* name, const std::string& element, double fallback) const {
    const pugi::xml_attribute a = node.attribute(name);
    return a ? parse_number(a.value(), element + "@" + name) : fallback;
  }
  double parse_number(const char* text, const std::string& field) const {
    const std::optional<double> v = core::finite_number(text);
    if (!v) fail(field, std::string("\"") + text + "\"", core::kNotADecimalNumber);
    return *v;
  }
  int integer(const pugi::xml_node& node, const char* name, const std::string& element) const {
    const double v = number(node, name, element);
    if (v != std::round(v) || std::abs(v) > 1e6)
      fail(element + "@" + name, number_text(v), "must be an integer (at most 1e6 in size)");
    return static_cast<int>(v);
  }
  std::string text(const pugi::xml_node& node, const char* name, const std::string& element) const {
    const pugi::xml_attribute a = node.attribute(name);
    if (!a) fail(element + "@" + name, "", "is missing");
    return a.value();
  }

  // m/s from a speed record's max and unit (default m/s).
  double speed(const pugi::xml_node& node, const std::string& element) const {
    const std::string unit = node.attribute("unit") ? node.attribute("unit").value() : "m/s";
    const std::string max = text(node, "max", element);
    if (max == "no limit" || max == "undefined") return 0.0;  // no limit: the scenario's default applies
    const double v = parse_number(max.c_str(), element + "@max");
    const double factor = unit == "m/s" ? 1.0 : unit == "km/h" ? 1.0 / 3.6 : unit == "mph" ? 0.44704 : 0.0;
    if (factor == 0.0) fail(element + "@unit", "\"" + unit + "\"", "unknown speed unit (expected m/s, km/h or mph)");
    if (!(v * factor >= 1.0 / 3.6 && v * factor <= 500.0 / 3.6))
      fail(element + "@max", max + " " + unit, "expected a speed limit within [1, 500] km/h");
    return v * factor;
  }

  Poly3 poly(const pugi::xml_node& node, const char* s_name, double s_base, const std::string& element) const {
    return {s_base + number(node, s_name, element), number(node, "a", element), number(node, "b", element),
            number(node, "c", element), number(node, "d", element)};
  }

  std::vector<Poly3> polys(const pugi::xml_node& parent, const char* child, const char* s_name, double s_base,
                           const std::string& element) const {
    std::vector<Poly3> out;
    for (const pugi::xml_node& n : parent.children(child))
      out.push_back(poly(n, s_name, s_base, element + "/" + child));
    std::stable_sort(out.begin(), out.end(), [](const Poly3& a, const Poly3& b) { return a.s0 < b.s0; });
    return out;
  }

  Link link(const pugi::xml_node& node, const std::string& element) const {
    Link l;
    if (!node) return l;
    const std::string type = text(node, "elementType", element);
    if (type == "road")
      l.type = Link::Type::road;
    else if (type == "junction")
      l.type = Link::Type::junction;
    else
      fail(element + "@elementType", "\"" + type + "\"", "expected \"road\" or \"junction\"");
    l.id = text(node, "elementId", element);
    if (l.type == Link::Type::road) {
      const std::string contact = node.attribute("contactPoint") ? node.attribute("contactPoint").value() : "start";
      if (contact != "start" && contact != "end")
        fail(element + "@contactPoint", "\"" + contact + "\"", "expected \"start\" or \"end\"");
      l.contact_end = contact == "end";
    }
    return l;
  }

  void geometry(Road& road, const pugi::xml_node& node) const {
    Geometry g;
    const std::string element = "road[id=" + road.id + "]/planView/geometry[s=" + node.attribute("s").value() + "]";
    g.s = number(node, "s", element);
    g.x = number(node, "x", element);
    g.y = number(node, "y", element);
    g.heading = number(node, "hdg", element);
    g.length = number(node, "length", element);
    if (g.length <= 0.0) fail(element + "@length", number_text(g.length), "must be positive");
    for (const auto& [name, value] : {std::pair{"@x", g.x}, {"@y", g.y}})
      if (std::abs(value) > core::kMaxCoordinate)
        fail(element + name, number_text(value),
             "is implausibly far from the origin (more than 10 000 km), as for JSON roads");
    const pugi::xml_node shape = node.first_child();
    const std::string kind = shape ? shape.name() : "";
    const std::string shape_element = element + "/" + kind;
    if (kind == "line") {
      g.kind = Geometry::Kind::line;
    } else if (kind == "arc") {
      g.kind = Geometry::Kind::arc;
      g.curvature = g.curvature_end = number(shape, "curvature", shape_element);
    } else if (kind == "spiral") {
      g.kind = Geometry::Kind::spiral;
      g.curvature = number(shape, "curvStart", shape_element);
      g.curvature_end = number(shape, "curvEnd", shape_element);
    } else if (kind == "poly3") {
      g.kind = Geometry::Kind::poly3;
      g.u = {0.0, 0.0, 1.0, 0.0, 0.0};
      g.v = {0.0, number(shape, "a", shape_element), number(shape, "b", shape_element),
             number(shape, "c", shape_element), number(shape, "d", shape_element)};
    } else if (kind == "paramPoly3") {
      g.kind = Geometry::Kind::param_poly3;
      g.u = {0.0, number(shape, "aU", shape_element), number(shape, "bU", shape_element),
             number(shape, "cU", shape_element), number(shape, "dU", shape_element)};
      g.v = {0.0, number(shape, "aV", shape_element), number(shape, "bV", shape_element),
             number(shape, "cV", shape_element), number(shape, "dV", shape_element)};
      const std::string range = shape.attribute("pRange") ? shape.attribute("pRange").value() : "normalized";
      if (range == "normalized")
        g.p_end = 1.0;
      else if (range == "arcLength")
        g.p_end = g.length;
      else
        fail(shape_element + "@pRange", "\"" + range + "\"", "expected \"normalized\" or \"arcLength\"");
    } else {
      fail(element, "<" + kind + ">", "unknown geometry (expected line, arc, spiral, poly3 or paramPoly3)");
    }
    for (const double k : {g.curvature, g.curvature_end})
      if (std::abs(k) > kMaxCurvature)
        fail(shape_element, number_text(k),
             "curvature beyond " + number_text(kMaxCurvature) + " 1/m (a radius under 0.1 m)");
    if (g.kind == Geometry::Kind::poly3 || g.kind == Geometry::Kind::param_poly3) tabulate_arc_length(g, shape_element);
    road.geometries.push_back(std::move(g));
  }

  // Arc length along the cubic (u(p), v(p)) at equal parameter steps; poly3 first
  // finds the parameter where the arc length equals the geometry's length.
  void tabulate_arc_length(Geometry& g, const std::string& element) const {
    const auto speed = [&](double p) { return std::hypot(g.u.at(p).d1, g.v.at(p).d1); };
    if (g.kind == Geometry::Kind::poly3) {
      double p = g.length;
      for (int it = 0; it < 50; ++it) {
        const double step = (internal::gauss_legendre(speed, 0.0, p, 16) - g.length) / speed(p);
        p -= step;
        if (std::abs(step) < 1e-12 * g.length) break;
      }
      if (!(p > 0.0)) fail(element, number_text(g.length), "no parameter range gives this length");
      g.p_end = p;
    }
    g.arc_lengths.assign(kArcTable, 0.0);
    for (int i = 1; i < kArcTable; ++i)
      g.arc_lengths[static_cast<std::size_t>(i)] =
          g.arc_lengths[static_cast<std::size_t>(i - 1)] +
          internal::gauss_legendre(speed, g.p_end * (i - 1) / (kArcTable - 1), g.p_end * i / (kArcTable - 1), 1);
    if (!(g.arc_lengths.back() > 0.0 && g.arc_lengths.back() <= core::kMaxRouteLength))
      fail(element, number_text(g.arc_lengths.back()), "the cubic's length is zero, not finite or beyond 1000 km");
  }

  Lane lane(const pugi::xml_node& node, const LaneSection& section, const std::string& road_element) const {
    Lane l;
    l.id = integer(node, "id", road_element + "/lane");
    const std::string element =
        road_element + "/laneSection[s=" + number_text(section.s) + "]/lane[id=" + std::to_string(l.id) + "]";
    l.type = node.attribute("type") ? node.attribute("type").value() : "none";
    l.width = polys(node, "width", "sOffset", section.s, element);
    l.border = polys(node, "border", "sOffset", section.s, element);
    for (const pugi::xml_node& sp : node.children("speed"))
      l.speed.push_back({section.s + number(sp, "sOffset", element + "/speed"), speed(sp, element + "/speed")});
    std::stable_sort(l.speed.begin(), l.speed.end(),
                     [](const SpeedRecord& a, const SpeedRecord& b) { return a.s0 < b.s0; });
    if (const pugi::xml_node links = node.child("link")) {
      if (const pugi::xml_node p = links.child("predecessor"))
        l.predecessor = integer(p, "id", element + "/link/predecessor");
      if (const pugi::xml_node s = links.child("successor"))
        l.successor = integer(s, "id", element + "/link/successor");
    }
    if (l.width.empty() && l.border.empty() && l.type != "none")
      fail(element, "", "has neither width nor border records");
    return l;
  }

  Road road(const pugi::xml_node& node) const {
    Road r;
    r.id = text(node, "id", "road");
    const std::string element = "road[id=" + r.id + "]";
    r.name = node.attribute("name").value();
    r.junction = node.attribute("junction") ? node.attribute("junction").value() : "-1";
    r.length = number(node, "length", element);
    if (r.length <= 0.0 || r.length > core::kMaxRouteLength)
      fail(element + "@length", number_text(r.length), "must be positive and at most 1000 km");
    if (const pugi::xml_node links = node.child("link")) {
      r.predecessor = link(links.child("predecessor"), element + "/link/predecessor");
      r.successor = link(links.child("successor"), element + "/link/successor");
    }
    for (const pugi::xml_node& type : node.children("type"))
      if (const pugi::xml_node sp = type.child("speed"))
        r.speed.push_back({number(type, "s", element + "/type"), speed(sp, element + "/type/speed")});
    std::stable_sort(r.speed.begin(), r.speed.end(),
                     [](const SpeedRecord& a, const SpeedRecord& b) { return a.s0 < b.s0; });
    const pugi::xml_node plan_view = node.child("planView");
    for (const pugi::xml_node& g : plan_view.children("geometry")) geometry(r, g);
    if (r.geometries.empty()) fail(element + "/planView", "", "has no geometry");
    std::stable_sort(r.geometries.begin(), r.geometries.end(),
                     [](const Geometry& a, const Geometry& b) { return a.s < b.s; });
    check_joins(r, element);
    r.elevation = polys(node.child("elevationProfile"), "elevation", "s", 0.0, element + "/elevationProfile");
    r.superelevation = polys(node.child("lateralProfile"), "superelevation", "s", 0.0, element + "/lateralProfile");
    const pugi::xml_node lanes = node.child("lanes");
    r.lane_offset = polys(lanes, "laneOffset", "s", 0.0, element + "/lanes");
    for (const pugi::xml_node& sec : lanes.children("laneSection")) {
      LaneSection section;
      section.s = number(sec, "s", element + "/laneSection");
      for (const char* side : {"left", "right"})
        for (const pugi::xml_node& l : sec.child(side).children("lane"))
          section.lanes.push_back(lane(l, section, element));
      section.index_lanes();
      r.sections.push_back(std::move(section));
    }
    if (r.sections.empty()) fail(element + "/lanes", "", "has no laneSection");
    std::stable_sort(r.sections.begin(), r.sections.end(),
                     [](const LaneSection& a, const LaneSection& b) { return a.s < b.s; });
    for (std::size_t i = 0; i < r.sections.size(); ++i)
      r.sections[i].end = i + 1 < r.sections.size() ? r.sections[i + 1].s : r.length;
    check_profiles(r, element);
    return r;
  }

  // The road, or one that keeps its id, name, length, links and the problem that
  // makes it unusable (Road::problem); a road without an id refuses the file.
  Road usable_or_broken_road(const pugi::xml_node& node) const {
    try {
      return road(node);
    } catch (const InputError& e) {
      Road broken;
      broken.id = text(node, "id", "road");
      broken.name = node.attribute("name").value();
      broken.junction = node.attribute("junction") ? node.attribute("junction").value() : "-1";
      broken.length = std::isfinite(node.attribute("length").as_double()) ? node.attribute("length").as_double() : 0.0;
      broken.problem = e;
      return broken;
    }
  }

  // A piecewise cubic's values (derivative: `slope`) within +-limit over each record's
  // span, to the next record or `end`: five samples, which catch what no road has
  // (a bank of 1e300 rad) without refusing a cubic that is only wild past its span.
  void check_within(const std::vector<Poly3>& pieces, double end, double limit, bool slope, const std::string& element,
                    const std::string& what) const {
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const double to = i + 1 < pieces.size() ? pieces[i + 1].s0 : end, span = std::max(0.0, to - pieces[i].s0);
      for (int k = 0; k <= 4; ++k) {
        const SProfile p = pieces[i].at(pieces[i].s0 + span * k / 4.0);
        const double v = slope ? p.d1 : p.v;
        if (!(std::abs(v) <= limit))
          fail(element + "[s=" + number_text(pieces[i].s0) + "]", number_text(v),
               what + " beyond +-" + number_text(limit) + " (the limit of JSON roads where they have one)");
      }
    }
  }

  // The road's profiles and lane records within the limits of JSON roads (grade 30 %,
  // bank 15 deg) or of any road (offsets and widths 100 m), sections on the road.
  void check_profiles(const Road& r, const std::string& element) const {
    check_within(r.elevation, r.length, 0.3, true, element + "/elevationProfile/elevation", "a grade (dz/ds)");
    check_within(r.elevation, r.length, 1e4, false, element + "/elevationProfile/elevation", "a height (m)");
    check_within(r.superelevation, r.length, 15.0 * std::acos(-1.0) / 180.0, false,
                 element + "/lateralProfile/superelevation", "a bank angle (rad)");
    check_within(r.lane_offset, r.length, 100.0, false, element + "/lanes/laneOffset", "a lane offset (m)");
    for (const LaneSection& sec : r.sections) {
      if (!(sec.s >= -kMaxJoinGap && sec.s <= r.length + kMaxJoinGap))
        fail(element + "/laneSection@s", number_text(sec.s), "is not on the road [0, " + number_text(r.length) + "] m");
      for (const Lane& l : sec.lanes) {
        const std::string at =
            element + "/laneSection[s=" + number_text(sec.s) + "]/lane[id=" + std::to_string(l.id) + "]";
        check_within(l.width, sec.end, 100.0, false, at + "/width", "a lane width (m)");
        check_within(l.border, sec.end, 1000.0, false, at + "/border", "a lane border (m)");
      }
    }
  }

  // A junction and its connections; a connection that cannot be followed keeps its
  // problem instead of refusing the file (Connection::problem).
  Junction junction(const pugi::xml_node& node, const Network& net) const {
    Junction junction;
    junction.id = text(node, "id", "junction");
    junction.name = node.attribute("name").value();
    junction.direct = std::string(node.attribute("type").value()) == "direct";
    const std::string element = "junction[id=" + junction.id + "]";
    for (const pugi::xml_node& c : node.children("connection")) {
      Connection con;
      con.id = c.attribute("id").value();
      const std::string at = element + "/connection[id=" + con.id + "]";
      con.incoming = c.attribute("incomingRoad").value();
      const bool direct = junction.direct || (c.attribute("linkedRoad") && !c.attribute("connectingRoad"));
      const char* linked = direct ? "linkedRoad" : "connectingRoad";
      con.connecting = c.attribute(linked).value();
      const std::string contact = c.attribute("contactPoint") ? c.attribute("contactPoint").value() : "start";
      con.contact_end = contact == "end";
      for (const pugi::xml_node& l : c.children("laneLink"))
        con.lane_links.emplace_back(integer(l, "from", element + "/laneLink"), integer(l, "to", element + "/laneLink"));
      if (con.incoming.empty())
        con.problem = at + "@incomingRoad: is missing";
      else if (con.connecting.empty())
        con.problem = at + "@" + linked + ": is missing";
      else if (contact != "start" && contact != "end")
        con.problem = at + "@contactPoint = \"" + contact + "\": expected \"start\" or \"end\"";
      else
        for (const std::string* id : {&con.incoming, &con.connecting})
          if (!net.find_road(*id)) con.problem = at + " = " + *id + ": refers to a road the file does not have";
      junction.connections.push_back(std::move(con));
    }
    return junction;
  }

  // Consecutive geometries must meet where the next one starts, and the last must end at the road's length.
  void check_joins(const Road& r, const std::string& element) const {
    for (std::size_t i = 0; i + 1 < r.geometries.size(); ++i) {
      const Geometry& next = r.geometries[i + 1];
      const ReferencePoint end = reference_at(r, next.s, false);
      const double gap = std::hypot(end.x - next.x, end.y - next.y);
      if (gap > kMaxJoinGap)
        fail(element + "/planView/geometry[s=" + number_text(next.s) + "]", number_text(gap) + " m",
             "does not join the previous geometry's end (gap above " + number_text(kMaxJoinGap) + " m)");
    }
    const Geometry& last = r.geometries.back();
    if (std::abs(last.s + last.length - r.length) > kMaxJoinGap)
      fail(element + "@length", number_text(r.length),
           "differs from the end of its last geometry at s = " + number_text(last.s + last.length));
  }

 private:
  std::string source_;
};

}  // namespace

Network parse_network(const std::string& xml, const std::string& source) {
  pugi::xml_document doc;
  internal::load_xml(doc, xml, source);
  const Reader reader(source);
  const pugi::xml_node root = doc.child("OpenDRIVE");
  if (!root)
    reader.fail("", "<" + std::string(doc.first_child().name()) + ">",
                "is not an OpenDRIVE file (no <OpenDRIVE> root)");
  Network net;
  net.source = source;
  if (const pugi::xml_node h = root.child("header")) {
    net.header.rev_major = h.attribute("revMajor").as_int(1);
    net.header.rev_minor = h.attribute("revMinor").as_int(0);
    net.header.name = h.attribute("name").value();
    net.header.geo_reference = h.child("geoReference").text().get();
    if (const pugi::xml_node o = h.child("offset")) {
      net.header.offset_x = reader.number(o, "x", "header/offset", 0.0);
      net.header.offset_y = reader.number(o, "y", "header/offset", 0.0);
      net.header.offset_z = reader.number(o, "z", "header/offset", 0.0);
      net.header.offset_heading = reader.number(o, "hdg", "header/offset", 0.0);
    }
  }
  for (const pugi::xml_node& r : root.children("road")) {
    net.roads.push_back(reader.usable_or_broken_road(r));
    if (!net.road_index.emplace(net.roads.back().id, net.roads.size() - 1).second)
      reader.fail("road@id", net.roads.back().id, "is used by two roads");
  }
  if (net.roads.empty()) reader.fail("OpenDRIVE", "", "has no road");
  if (std::all_of(net.roads.begin(), net.roads.end(), [](const Road& r) { return r.problem.has_value(); }))
    throw *net.roads.front().problem;
  for (const pugi::xml_node& j : root.children("junction")) net.junctions.push_back(reader.junction(j, net));
  for (std::size_t i = 0; i < net.junctions.size(); ++i)
    net.junction_index.emplace(net.junctions[i].id, i);  // the first of a repeated id, as a scan finds
  return net;
}

Network read_network(const std::string& path) {
  return parse_network(read_input_file(path, "an OpenDRIVE file"), path);
}

namespace {
// The element with this id: through the index when it covers every element, else by a scan.
template <class T>
const T* find_by_id(const std::vector<T>& all, const std::unordered_map<std::string, std::size_t>& index,
                    const std::string& id) {
  if (index.size() == all.size() && !all.empty()) {
    const auto it = index.find(id);
    return it == index.end() ? nullptr : &all[it->second];
  }
  for (const T& e : all)
    if (e.id == id) return &e;
  return nullptr;
}
}  // namespace

const Road* Network::find_road(const std::string& id) const { return find_by_id(roads, road_index, id); }

const Junction* Network::find_junction(const std::string& id) const {
  return find_by_id(junctions, junction_index, id);
}

}  // namespace calmride::scenarios::opendrive
