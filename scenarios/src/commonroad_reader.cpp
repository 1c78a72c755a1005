// Reading a CommonRoad scenario (2018b, 2020a) with pugixml. Every error names
// the file, the element (lanelet[id=7]/leftBound/point[3]/x) and the value.
#include "calmride/scenarios/commonroad.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/input_file.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "xml_load.hpp"

#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace calmride::scenarios::commonroad {
namespace {

constexpr double kMaxLaneWidth = 30.0;      // m
constexpr double kMaxObstacleSize = 100.0;  // m, a road user's extent
constexpr double kMaxRegionSize = 1e4;      // m, a goal region's
constexpr std::size_t kMaxStates = 100000;  // a road user's recorded states

// Max-speed traffic sign ids (2020a trafficSignID): Germany's 274, the USA's R2-1 and
// the named form some converters write. Their additionalValue is m/s.
bool is_max_speed_sign(const std::string& id) {
  return id == "274" || id == "R2-1" || id == "MAX_SPEED" || id == "max_speed";
}

std::string element_of(const std::string& kind, const std::string& id) { return kind + "[id=" + id + "]"; }

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& value, const std::string& problem) const {
    throw InputError(source_, element, value, problem);
  }

  double number(const pugi::xml_node& node, const char* child, const std::string& element) const {
    const pugi::xml_node c = node.child(child);
    const std::string where = element + "/" + child;
    if (!c) fail(where, "", "is missing");
    const std::optional<double> v = core::finite_number(c.text().get());
    if (!v) fail(where, std::string("\"") + c.text().get() + "\"", core::kNotADecimalNumber);
    if (std::abs(*v) > core::kMaxCoordinate) fail(where, number_text(*v), "must lie within 1e7 of 0");
    return *v;
  }

  std::string id(const pugi::xml_node& node, const std::string& kind) const {
    const std::string v = node.attribute("id").value();
    if (v.empty()) fail(kind, "", "has no id");
    return v;
  }
  std::string ref(const pugi::xml_node& node, const std::string& element) const {
    const std::string v = node.attribute("ref").value();
    if (v.empty()) fail(element + "/" + node.name(), "", "has no ref");
    return v;
  }

  // <exact>v</exact> or <intervalStart>a</intervalStart><intervalEnd>b</intervalEnd>.
  Range range(const pugi::xml_node& node, const std::string& element) const {
    if (node.child("exact")) {
      const double v = number(node, "exact", element);
      return {v, v};
    }
    const Range r{number(node, "intervalStart", element), number(node, "intervalEnd", element)};
    if (r.low > r.high) fail(element, number_text(r.low) + " > " + number_text(r.high), "is an empty interval");
    return r;
  }

  std::vector<Eigen::Vector2d> points(const pugi::xml_node& bound, const std::string& element) const {
    std::vector<Eigen::Vector2d> out;
    for (const pugi::xml_node p : bound.children("point")) {
      const std::string where = element + "/point[" + std::to_string(out.size()) + "]";
      out.emplace_back(number(p, "x", where), number(p, "y", where));
    }
    return out;
  }

  // The shapes under `node` (a <shape> or <position>): rectangles (length, width, optional
  // orientation and center), circles (radius, optional center), polygons (three points at
  // least) and shape groups of them, appended to `out`; each within (0, max_size) m.
  void shapes(const pugi::xml_node& node, const std::string& element, double max_size, std::vector<Shape>& out) const {
    int index = 0;
    for (const pugi::xml_node s : node.children()) {
      const std::string name = s.name(), where = element + "/" + name + "[" + std::to_string(index++) + "]";
      if (name == "shapeGroup") {
        shapes(s, where, max_size, out);
        continue;
      }
      const Eigen::Vector2d centre = s.child("center")
                                         ? Eigen::Vector2d(number(s.child("center"), "x", where + "/center"),
                                                           number(s.child("center"), "y", where + "/center"))
                                         : Eigen::Vector2d::Zero();
      double size = 0.0;
      if (name == "rectangle") {
        const double length = number(s, "length", where), width = number(s, "width", where);
        out.push_back(rectangle(length, width, centre, s.child("orientation") ? number(s, "orientation", where) : 0.0));
        size = std::min(length, width) > 0.0 ? std::max(length, width) : 0.0;
      } else if (name == "circle") {
        out.push_back(circle(number(s, "radius", where), centre));
        size = 2.0 * out.back().radius;
      } else if (name == "polygon") {
        Shape p{points(s, where), 0.0};
        if (p.vertices.size() < 3)
          fail(where, std::to_string(p.vertices.size()) + (p.vertices.size() == 1 ? " point" : " points"),
               "a polygon needs three at least");
        double area = 0.0;
        for (std::size_t i = 0, j = p.vertices.size() - 1; i < p.vertices.size(); j = i++)
          area += p.vertices[j].x() * p.vertices[i].y() - p.vertices[i].x() * p.vertices[j].y();
        size = std::abs(area) > 1e-6 ? 2.0 * bounds(p).radius : 0.0;
        out.push_back(std::move(p));
      } else {
        continue;  // not a shape (a <point> position, whitespace)
      }
      if (!(size > 0.0 && size < max_size))
        fail(where, "size " + number_text(size) + " m",
             "expected a shape of size within (0, " + number_text(max_size) + ") m");
    }
  }

  // A shape's centre: a point, a rectangle's or circle's center, a polygon's vertex mean.
  std::optional<Eigen::Vector2d> centre(const pugi::xml_node& position, const std::string& element) const {
    if (const pugi::xml_node p = position.child("point"))
      return Eigen::Vector2d(number(p, "x", element + "/point"), number(p, "y", element + "/point"));
    for (const char* shape : {"rectangle", "circle"})
      if (const pugi::xml_node s = position.child(shape)) {
        const std::string where = element + "/" + shape + "/center";
        if (!s.child("center")) fail(where, "", "is missing");
        return Eigen::Vector2d(number(s.child("center"), "x", where), number(s.child("center"), "y", where));
      }
    if (const pugi::xml_node s = position.child("polygon")) {
      const std::vector<Eigen::Vector2d> v = points(s, element + "/polygon");
      if (v.empty()) fail(element + "/polygon", "", "has no points");
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (const Eigen::Vector2d& q : v) sum += q;
      return sum / static_cast<double>(v.size());
    }
    return std::nullopt;
  }

  Lanelet lanelet(const pugi::xml_node& node) const {
    Lanelet l;
    l.id = id(node, "lanelet");
    const std::string element = element_of("lanelet", l.id);
    for (const auto& [name, into] : {std::pair{"leftBound", &l.left}, std::pair{"rightBound", &l.right}}) {
      const pugi::xml_node bound = node.child(name);
      if (!bound) fail(element + "/" + name, "", "is missing");
      *into = points(bound, element + "/" + name);
      if (into->size() < 2)
        fail(element + "/" + name, std::to_string(into->size()) + (into->size() == 1 ? " point" : " points"),
             "needs two at least");
    }
    if (l.left.size() != l.right.size())
      fail(element, std::to_string(l.left.size()) + " left and " + std::to_string(l.right.size()) + " right points",
           "the bounds must have as many points (point i of one lies beside point i of the other)");
    for (std::size_t i = 0; i < l.left.size(); ++i)
      if (!((l.left[i] - l.right[i]).norm() <= kMaxLaneWidth))
        fail(element + "/leftBound/point[" + std::to_string(i) + "]",
             "width " + number_text((l.left[i] - l.right[i]).norm()) + " m",
             "is farther from the right bound's point than a lane is wide (" + number_text(kMaxLaneWidth) + " m)");
    for (const pugi::xml_node s : node.children("successor")) l.successors.push_back(ref(s, element));
    for (const pugi::xml_node s : node.children("predecessor")) l.predecessors.push_back(ref(s, element));
    for (const auto& [name, into, same] : {std::tuple{"adjacentLeft", &l.adjacent_left, &l.left_same_direction},
                                           std::tuple{"adjacentRight", &l.adjacent_right, &l.right_same_direction}})
      if (const pugi::xml_node a = node.child(name)) {
        *into = ref(a, element);
        *same = std::string(a.attribute("drivingDir").value()) != "opposite";
      }
    for (const pugi::xml_node t : node.children("laneletType")) l.types.emplace_back(t.text().get());
    if (node.child("speedLimit"))
      l.v_max = positive_speed(number(node, "speedLimit", element), element + "/speedLimit");
    return l;
  }

  double positive_speed(double v, const std::string& element) const {
    if (!(v >= 1.0 / 3.6 && v <= 500.0 / 3.6))
      fail(element, number_text(v) + " m/s", "expected a speed limit within [1, 500] km/h");
    return v;
  }

  // Max-speed signs by id: the value of each sign that has one.
  std::unordered_map<std::string, double> speed_signs(const pugi::xml_node& root) const {
    std::unordered_map<std::string, double> out;
    for (const pugi::xml_node sign : root.children("trafficSign")) {
      const std::string sid = id(sign, "trafficSign"), element = element_of("trafficSign", sid);
      for (const pugi::xml_node e : sign.children("trafficSignElement"))
        if (is_max_speed_sign(e.child("trafficSignID").text().get()) && e.child("additionalValue"))
          out[sid] = positive_speed(number(e, "additionalValue", element + "/trafficSignElement"),
                                    element + "/trafficSignElement/additionalValue");
    }
    return out;
  }

  Obstacle::State state(const pugi::xml_node& node, const std::string& element, double orientation) const {
    Obstacle::State s;
    const std::optional<Eigen::Vector2d> c =
        node.child("position") ? centre(node.child("position"), element + "/position") : std::nullopt;
    if (!c) fail(element + "/position", "", "is missing or not a point or shape");
    s.x = c->x(), s.y = c->y();
    s.orientation =
        node.child("orientation") ? range(node.child("orientation"), element + "/orientation").mid() : orientation;
    if (!node.child("time")) fail(element + "/time", "", "is missing");
    const Range t = range(node.child("time"), element + "/time");
    if (t.low != std::round(t.low) || std::abs(t.low) > 1e7)
      fail(element + "/time", number_text(t.low), "must be a whole time step");
    s.time_step = static_cast<int>(t.low);
    return s;
  }

  // 2018b <obstacle> with <role>, or 2020a <staticObstacle>/<dynamicObstacle>.
  Obstacle obstacle(const pugi::xml_node& node) const {
    Obstacle o;
    o.id = id(node, node.name());
    const std::string element = element_of(node.name(), o.id);
    o.type = node.child("type").text().get();
    o.dynamic =
        std::string(node.name()) == "dynamicObstacle" || std::string(node.child("role").text().get()) == "dynamic";
    if (!node.child("shape")) fail(element + "/shape", "", "is missing");
    shapes(node.child("shape"), element + "/shape", kMaxObstacleSize, o.shapes);
    if (o.shapes.size() == 1 && !o.shapes.front().circle() && o.shapes.front().vertices.size() == 4 &&
        node.child("shape").child("rectangle")) {
      const pugi::xml_node r = node.child("shape").child("rectangle");
      o.length = number(r, "length", element), o.width = number(r, "width", element);
    } else {
      o.length = o.width = 2.0 * reach(o.shapes);  // drawn as the box about its position holding its shapes
    }
    if (!node.child("initialState")) fail(element + "/initialState", "", "is missing");
    o.states.push_back(state(node.child("initialState"), element + "/initialState", 0.0));
    const std::size_t count = std::distance(node.child("trajectory").children("state").begin(),
                                            node.child("trajectory").children("state").end());
    if (count > kMaxStates)
      fail(element + "/trajectory", std::to_string(count) + " states",
           "expected at most " + std::to_string(kMaxStates) + " (" + std::to_string(kMaxStates / 36000) +
               " h at 0.1 s)");
    int n = 0;
    for (const pugi::xml_node st : node.child("trajectory").children("state")) {
      const std::string where = element + "/trajectory/state[" + std::to_string(n++) + "]";
      o.states.push_back(state(st, where, o.states.back().orientation));
      if (o.states.back().time_step <= o.states[o.states.size() - 2].time_step)
        fail(where + "/time", std::to_string(o.states.back().time_step), "must follow the state before in time");
    }
    return o;
  }

  GoalState goal_state(const pugi::xml_node& goal, const std::string& where) const {
    GoalState out;
    if (const pugi::xml_node pos = goal.child("position")) {
      for (const pugi::xml_node l : pos.children("lanelet")) out.lanelets.push_back(ref(l, where + "/position"));
      shapes(pos, where + "/position", kMaxRegionSize, out.shapes);
    }
    for (const auto& [name, into] : {std::pair{"time", &out.time_step}, std::pair{"orientation", &out.orientation},
                                     std::pair{"velocity", &out.velocity}})
      if (goal.child(name)) *into = range(goal.child(name), where + "/" + name);
    return out;
  }

  PlanningProblem problem(const pugi::xml_node& node) const {
    PlanningProblem p;
    p.id = id(node, "planningProblem");
    const std::string element = element_of("planningProblem", p.id);
    const pugi::xml_node init = node.child("initialState");
    if (!init) fail(element + "/initialState", "", "is missing");
    const Obstacle::State s = state(init, element + "/initialState", 0.0);
    if (!init.child("orientation")) fail(element + "/initialState/orientation", "", "is missing");
    p.position = {s.x, s.y};
    p.orientation = s.orientation;
    p.time_step = s.time_step;
    if (!init.child("velocity")) fail(element + "/initialState/velocity", "", "is missing");
    p.velocity = range(init.child("velocity"), element + "/initialState/velocity").mid();
    if (!(p.velocity >= 0.0 && p.velocity <= 500.0 / 3.6))
      fail(element + "/initialState/velocity", number_text(p.velocity) + " m/s",
           "expected a speed within [0, 500] km/h");
    int g = 0;
    for (const pugi::xml_node goal : node.children("goalState")) {
      const std::string where = element + "/goalState[" + std::to_string(g++) + "]";
      p.goals.push_back(goal_state(goal, where));
      const GoalState& last = p.goals.back();
      p.goal_lanelets.insert(p.goal_lanelets.end(), last.lanelets.begin(), last.lanelets.end());
      if (const pugi::xml_node pos = goal.child("position"))
        if (const auto c = centre(pos, where + "/position")) p.goal_points.push_back(*c);
      if (g == 1) p.goal_time = last.time_step, p.goal_velocity = last.velocity;
    }
    return p;
  }

 private:
  std::string source_;
};

void check_links(const Document& d, const Reader& reader) {
  for (const Lanelet& l : d.lanelets) {
    const std::string element = element_of("lanelet", l.id);
    for (const auto* refs : {&l.successors, &l.predecessors})
      for (const std::string& r : *refs)
        if (!d.find(r))
          reader.fail(element + (refs == &l.successors ? "/successor" : "/predecessor"), r,
                      "names no lanelet of the file");
  }
}

}  // namespace

std::vector<Eigen::Vector2d> Lanelet::centre() const {
  std::vector<Eigen::Vector2d> c(left.size());
  for (std::size_t i = 0; i < left.size(); ++i) c[i] = 0.5 * (left[i] + right[i]);
  return c;
}

double Lanelet::length() const {
  double sum = 0.0;
  const std::vector<Eigen::Vector2d> c = centre();
  for (std::size_t i = 1; i < c.size(); ++i) sum += (c[i] - c[i - 1]).norm();
  return sum;
}

const Lanelet* Document::find(const std::string& id) const {
  const auto it = lanelet_index.find(id);
  return it == lanelet_index.end() ? nullptr : &lanelets[it->second];
}

Document parse_document(const std::string& xml, const std::string& source) {
  pugi::xml_document doc;
  internal::load_xml(doc, xml, source);
  const Reader reader(source);
  const pugi::xml_node root = doc.child("commonRoad");
  if (!root)
    reader.fail("", "<" + std::string(doc.first_child().name()) + ">",
                "is not a CommonRoad file (no <commonRoad> root)");
  Document d;
  d.source = source;
  d.version = root.attribute("commonRoadVersion").value();
  d.benchmark_id = root.attribute("benchmarkID").value();
  if (d.version != "2018b" && d.version != "2020a")
    reader.fail("commonRoad@commonRoadVersion", "\"" + d.version + "\"", "calmride reads CommonRoad 2018b and 2020a");
  const char* step = root.attribute("timeStepSize").value();
  d.time_step = core::finite_number(step).value_or(0.0);
  if (!(d.time_step > 0.0 && d.time_step <= 10.0))
    reader.fail("commonRoad@timeStepSize", std::string("\"") + step + "\"", "expected a time step within (0, 10] s");
  const std::unordered_map<std::string, double> signs = reader.speed_signs(root);
  for (const pugi::xml_node node : root.children("lanelet")) {
    Lanelet l = reader.lanelet(node);
    for (const pugi::xml_node r : node.children("trafficSignRef"))
      if (const auto it = signs.find(r.attribute("ref").value()); it != signs.end())
        l.v_max = std::min(l.v_max.value_or(it->second), it->second);
    if (!d.lanelet_index.emplace(l.id, d.lanelets.size()).second)
      reader.fail(element_of("lanelet", l.id), l.id, "a second lanelet has this id");
    d.lanelets.push_back(std::move(l));
  }
  if (d.lanelets.empty()) reader.fail("commonRoad", "", "has no lanelet");
  check_links(d, reader);
  for (const pugi::xml_node node : root.children())
    if (std::strcmp(node.name(), "obstacle") == 0 || std::strcmp(node.name(), "staticObstacle") == 0 ||
        std::strcmp(node.name(), "dynamicObstacle") == 0)
      d.obstacles.push_back(reader.obstacle(node));
  for (const pugi::xml_node node : root.children("planningProblem")) d.problems.push_back(reader.problem(node));
  return d;
}

Document read_document(const std::string& path) {
  return parse_document(read_input_file(path, "a CommonRoad file"), path);
}

}  // namespace calmride::scenarios::commonroad
