#pragma once
// ASAM OpenDRIVE 1.4-1.8 roads: the file's model (reference lines, lanes,
// speeds, elevation, superelevation, links, junctions), its evaluation at a
// station s, and the conversion of a chain of roads and one lane into a
// calmride Scenario. The mapping is documented in docs/SCENARIOS.md.
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/scenario.hpp"

#include <optional>
#include <string>
#include <utility>
#include <unordered_map>
#include <vector>

namespace calmride::scenarios::opendrive {

// A function of s at one s: its value and first two derivatives (d/ds, d2/ds2).
struct SProfile {
  double v = 0.0, d1 = 0.0, d2 = 0.0;
};

// a + b ds + c ds^2 + d ds^3 with ds = s - s0 (s0 absolute along the road).
struct Poly3 {
  double s0 = 0.0, a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  SProfile at(double s) const;
};
// A piecewise cubic: the record in force at s is the last one with s0 <= s
// (the first one before it). Empty: zero. At a record's start, `after` false takes
// the record that ends there: the end of a piece lying before s, whose value,
// slope and curvature are that record's (the next one's gave lanes driven against
// s a wrong cubic on each piece, and curvature blips where records start).
SProfile profile_at(const std::vector<Poly3>& pieces, double s, bool after = true);

struct Geometry {
  enum class Kind { line, arc, spiral, poly3, param_poly3 };
  Kind kind = Kind::line;
  double s = 0.0, x = 0.0, y = 0.0, heading = 0.0, length = 0.0;  // m, rad
  double curvature = 0.0, curvature_end = 0.0;                    // 1/m: arc (both equal), spiral (start, end)
  Poly3 u, v;                       // local coordinates as cubics in the parameter p (poly3: u = p)
  double p_end = 0.0;               // parameter at the geometry's end
  std::vector<double> arc_lengths;  // m, along the cubic at p_end * i / (size - 1)
};

struct SpeedRecord {
  double s0 = 0.0;     // m, absolute along the road
  double v_max = 0.0;  // m/s
};

struct Lane {
  int id = 0;  // > 0 left of the reference line, < 0 right
  std::string type;
  std::vector<Poly3> width, border;  // border: outer edge's t (used only without width records)
  std::vector<SpeedRecord> speed;
  std::optional<int> predecessor, successor;
};

struct LaneSection {
  double s = 0.0, end = 0.0;       // m
  std::vector<Lane> lanes;         // left and right lanes, in the file's order; the centre lane has no width
  std::vector<std::size_t> by_id;  // indices into lanes sorted by id (the first of equal ids first); see index_lanes
  void index_lanes();              // fills by_id: lane() then searches in log time
  const Lane* lane(int id) const;  // the first lane of that id, null if none
};

struct Link {
  enum class Type { none, road, junction };
  Type type = Type::none;
  std::string id;
  bool contact_end = false;  // contactPoint="end" (roads only)
};

struct Road {
  std::string id, name, junction = "-1";
  double length = 0.0;
  Link predecessor, successor;
  std::vector<Geometry> geometries;
  std::vector<Poly3> lane_offset, elevation, superelevation;
  std::vector<LaneSection> sections;
  std::vector<SpeedRecord> speed;  // road type speed records
  // Why the road cannot be used (a record no road has, a zero-length geometry):
  // raised only when a route needs the road, so that one broken road does not
  // refuse a file's others. Such a road keeps only its id, name, length and links.
  std::optional<InputError> problem;
  bool in_junction() const { return junction != "-1"; }
  const LaneSection& section_at(double s) const;
};

// connecting: the connectingRoad, or in a direct junction (OpenDRIVE 1.7) the
// linkedRoad, which the route then enters directly.
struct Connection {
  std::string id, incoming, connecting;
  bool contact_end = false;                     // the connecting road is entered at its end
  std::vector<std::pair<int, int>> lane_links;  // (incoming lane, connecting lane)
  // Why the connection cannot be followed (a missing attribute, a road the file does
  // not have), "" if it can: raised only when a route needs it, so that a file's broken
  // or unsupported junction does not refuse the roads that never use it.
  std::string problem;
};

struct Junction {
  std::string id, name;
  bool direct = false;  // type="direct": roads joined without connecting roads
  std::vector<Connection> connections;
};

struct Header {
  int rev_major = 1, rev_minor = 0;
  std::string name, geo_reference;  // geoReference: the PROJ string, as written
  double offset_x = 0.0, offset_y = 0.0, offset_z = 0.0, offset_heading = 0.0;  // <offset>: Scenario::map_frame
  bool has_offset() const { return offset_x != 0.0 || offset_y != 0.0 || offset_z != 0.0 || offset_heading != 0.0; }
};

struct Network {
  std::string source;
  Header header;
  std::vector<Road> roads;
  std::vector<Junction> junctions;
  // By id: from the indexes parse_network builds (a file's ids are unique), else by a scan.
  const Road* find_road(const std::string& id) const;
  const Junction* find_junction(const std::string& id) const;
  std::unordered_map<std::string, std::size_t> road_index, junction_index;  // id -> position
};

// Throws InputError naming the source, the element and the value: for the file, or
// (Road::problem) for a road, kept until a route needs it; a file none of whose roads
// can be used is refused with the first road's problem.
Network parse_network(const std::string& xml, const std::string& source);
Network read_network(const std::string& path);

// The reference line at s (clamped to the road): position, heading, curvature
// and its rate. `after` picks the geometry starting at s at a joint.
struct ReferencePoint {
  double x = 0.0, y = 0.0, heading = 0.0, curvature = 0.0, curvature_rate = 0.0;
};
ReferencePoint reference_at(const Road& road, double s, bool after = true);

// Lateral positions t (m, + left of the reference line) of a lane's inner and
// outer edges at s, in the given section of the road.
struct LaneEdges {
  SProfile inner, outer;
  SProfile centre() const;
};
LaneEdges lane_edges(const Road& road, const LaneSection& section, int lane_id, double s, bool after = true);
// Every lane's edges at s, in the order of section.lanes: one walk out from the
// centre per side (lane_edges for each lane would walk it once per lane).
std::vector<LaneEdges> all_lane_edges(const Road& road, const LaneSection& section, double s);

// Height of the road surface at (s, t): elevation plus t tan(superelevation).
double surface_height(const Road& road, double s, double t);

// One line per road: id, name, length, lanes per side with types, junction.
std::string describe_roads(const Network& network);

// Fills the scenario's start, primitives, surface and drawn lanes from the
// chain of roads and the lane `selection` names (see RoadSelection).
void import_route(const Network& network, const RoadSelection& selection, Scenario& into);

}  // namespace calmride::scenarios::opendrive
