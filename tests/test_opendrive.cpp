// OpenDRIVE import and clothoid geometry against analytic answers and
// independent numerical integration (fine fixed-step rules written here).
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/scenario.hpp"
#include "lane_transition.hpp"
#include "route_invariants.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include <pugixml.hpp>

using namespace calmride::scenarios;
using namespace calmride::scenarios::opendrive;
using calmride::InputError;

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string geometry(double s, double x, double y, double hdg, double length, const std::string& shape) {
  return "<geometry s=\"" + num(s) + "\" x=\"" + num(x) + "\" y=\"" + num(y) + "\" hdg=\"" + num(hdg) + "\" length=\"" +
         num(length) + "\">" + shape + "</geometry>";
}

std::string width(double a, double b = 0.0, double s_offset = 0.0) {
  return "<width sOffset=\"" + num(s_offset) + "\" a=\"" + num(a) + "\" b=\"" + num(b) + "\" c=\"0\" d=\"0\"/>";
}

std::string lane(int id, const std::string& body, const std::string& type = "driving") {
  return "<lane id=\"" + std::to_string(id) + "\" type=\"" + type + "\">" + body + "</lane>";
}

// Right lanes -1 (3.5 m) and -2 (3.5 m) unless given.
std::string lanes(const std::string& right = lane(-1, width(3.5)) + lane(-2, width(3.5)), const std::string& left = "",
                  const std::string& before = "") {
  return "<lanes>" + before + "<laneSection s=\"0\">" + (left.empty() ? "" : "<left>" + left + "</left>") +
         "<center><lane id=\"0\" type=\"none\"/></center><right>" + right + "</right></laneSection></lanes>";
}

std::string road(const std::string& id, double length, const std::string& plan, const std::string& lanes_xml,
                 const std::string& links = "", const std::string& extra = "", const std::string& junction = "-1") {
  return "<road id=\"" + id + "\" length=\"" + num(length) + "\" junction=\"" + junction + "\"><link>" + links +
         "</link>" + extra + "<planView>" + plan + "</planView>" + lanes_xml + "</road>";
}

std::string file(const std::string& body) {
  return "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>" + body + "</OpenDRIVE>";
}

Network net(const std::string& body) { return parse_network(file(body), "test.xodr"); }

// A route through the network, on the test car (1.8 m wide, 0.2 m margins).
Route route_of(const Network& n, RoadSelection sel = {}) {
  Scenario s;
  s.source = n.source;
  s.name = "t";
  s.vehicle_width = 1.8;
  opendrive::import_route(n, sel, s);
  s.initial_speed = 10.0;
  Route route(std::move(s));
  calmride::test::expect_continuous(route, n.source);
  return route;
}

// Independent reference: the end point of a curve with heading theta(s),
// by the composite Simpson rule on n intervals.
Eigen::Vector2d simpson_end(const std::function<double(double)>& theta, double length, int n = 200000) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  const double h = length / n;
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * Eigen::Vector2d(std::cos(theta(i * h)), std::sin(theta(i * h)));
  }
  return sum * h / 3.0;
}

// Arc length of a parametric curve by a fine polyline.
double polyline_length(const std::function<Eigen::Vector2d(double)>& c, double p_end, int n = 200000) {
  double len = 0.0;
  Eigen::Vector2d prev = c(0.0);
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector2d p = c(p_end * i / n);
    len += (p - prev).norm();
    prev = p;
  }
  return len;
}

std::string expect_input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

}  // namespace

TEST(OpenDrive, ArcHasItsRadius) {
  const double r = 100.0;
  const Network n =
      net(road("1", r * kPi / 2, geometry(0, 0, 0, 0, r * kPi / 2, "<arc curvature=\"0.01\"/>"), lanes()));
  const Road& rd = n.roads.front();
  for (double theta : {0.3, 1.0, kPi / 2}) {
    const ReferencePoint p = reference_at(rd, r * theta);
    EXPECT_NEAR(p.x, r * std::sin(theta), 1e-9);
    EXPECT_NEAR(p.y, r * (1 - std::cos(theta)), 1e-9);
    EXPECT_NEAR(p.heading, theta, 1e-12);
    EXPECT_NEAR(p.curvature, 0.01, 1e-15);
  }
  // Lane -1's centre is 1.75 m right of the reference line: radius 101.75 m.
  const Route route = route_of(n);
  EXPECT_NEAR(route.at(10.0).curvature, 1.0 / 101.75, 1e-9);
  EXPECT_NEAR(route.length(), 101.75 * kPi / 2, 1e-6);
  const CentrePoint end = route.at(route.length());
  EXPECT_NEAR(end.x, 101.75, 1e-6);
  EXPECT_NEAR(end.y, 100.0, 1e-6);
}

TEST(OpenDrive, ClothoidEndMatchesIndependentIntegration) {
  const double k0 = 0.002, k1 = 0.03, length = 120.0, x0 = 10.0, y0 = -5.0, h0 = 0.3;
  const Network n = net(road(
      "1", length,
      geometry(0, x0, y0, h0, length, "<spiral curvStart=\"" + num(k0) + "\" curvEnd=\"" + num(k1) + "\"/>"), lanes()));
  const auto theta = [&](double s) { return h0 + k0 * s + 0.5 * (k1 - k0) / length * s * s; };
  for (double s : {17.0, 60.0, length}) {
    const Eigen::Vector2d d = simpson_end(theta, s);
    const ReferencePoint p = reference_at(n.roads.front(), s);
    EXPECT_NEAR(p.x, x0 + d.x(), 1e-9) << s;
    EXPECT_NEAR(p.y, y0 + d.y(), 1e-9) << s;
    EXPECT_NEAR(p.heading, theta(s), 1e-12);
    EXPECT_NEAR(p.curvature, k0 + (k1 - k0) * s / length, 1e-12);
  }
}

TEST(OpenDrive, Poly3IsMappedToArcLength) {
  // v(u) = 0.5 + 0.1 u + 0.004 u^2 - 0.00005 u^3 for u in [0, 40], in a frame at (3, 4) turned by 0.2 rad.
  const double a = 0.5, b = 0.1, c = 0.004, d = -0.00005, u_end = 40.0, h = 0.2;
  const auto v = [&](double u) { return a + u * (b + u * (c + u * d)); };
  const double length = polyline_length([&](double u) { return Eigen::Vector2d(u, v(u)); }, u_end);
  const Network n =
      net(road("1", length,
               geometry(0, 3, 4, h, length,
                        "<poly3 a=\"" + num(a) + "\" b=\"" + num(b) + "\" c=\"" + num(c) + "\" d=\"" + num(d) + "\"/>"),
               lanes()));
  const Road& rd = n.roads.front();
  EXPECT_NEAR(rd.geometries.front().p_end, u_end, 1e-6);
  for (double u : {10.0, 25.0, u_end}) {
    const double s = polyline_length([&](double q) { return Eigen::Vector2d(q, v(q)); }, u, 100000);
    const ReferencePoint p = reference_at(rd, s);
    EXPECT_NEAR(p.x, 3 + u * std::cos(h) - v(u) * std::sin(h), 1e-6) << u;
    EXPECT_NEAR(p.y, 4 + u * std::sin(h) + v(u) * std::cos(h), 1e-6) << u;
    const double slope = b + u * (2 * c + 3 * d * u), curve = 2 * c + 6 * d * u;
    EXPECT_NEAR(p.heading, h + std::atan(slope), 1e-9);
    EXPECT_NEAR(p.curvature, curve / std::pow(1 + slope * slope, 1.5), 1e-9);
  }
}

TEST(OpenDrive, ParamPoly3BothRangesGiveTheSameCurve) {
  // U(p) = 30 p + 5 p^2, V(p) = 10 p^2 - 3 p^3 on p in [0, 1]; the arcLength form
  // is the same curve in p' = p * length.
  const auto curve = [](double p) { return Eigen::Vector2d(30 * p + 5 * p * p, 10 * p * p - 3 * p * p * p); };
  const double length = polyline_length(curve, 1.0);
  const double L = length;
  const std::string normalized =
      "<paramPoly3 aU=\"0\" bU=\"30\" cU=\"5\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"10\" dV=\"-3\" pRange=\"normalized\"/>";
  const std::string arc = "<paramPoly3 aU=\"0\" bU=\"" + num(30 / L) + "\" cU=\"" + num(5 / (L * L)) +
                          "\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"" + num(10 / (L * L)) + "\" dV=\"" +
                          num(-3 / (L * L * L)) + "\" pRange=\"arcLength\"/>";
  for (const std::string& shape : {normalized, arc}) {
    const Network n = net(road("1", length, geometry(0, 0, 0, 0, length, shape), lanes()));
    const ReferencePoint end = reference_at(n.roads.front(), length);
    EXPECT_NEAR(end.x, 35.0, 1e-6);
    EXPECT_NEAR(end.y, 7.0, 1e-6);
    // Halfway along the arc length: the point of the curve whose polyline length is half.
    double lo = 0, hi = 1;
    for (int i = 0; i < 40; ++i)
      ((polyline_length(curve, 0.5 * (lo + hi), 20000) < 0.5 * length) ? lo : hi) = 0.5 * (lo + hi);
    const ReferencePoint mid = reference_at(n.roads.front(), 0.5 * length);
    EXPECT_NEAR(mid.x, curve(lo).x(), 1e-4);
    EXPECT_NEAR(mid.y, curve(lo).y(), 1e-4);
  }
}

TEST(OpenDrive, ConsecutiveGeometriesJoinAndGapsAreErrors) {
  // Line, clothoid, arc, clothoid, line: start points from an independent integration.
  const double k = 1.0 / 50.0, ls = 30.0, la = 40.0;
  std::string plan = geometry(0, 0, 0, 0, 20, "<line/>");
  double x = 20, y = 0, h = 0, s = 20;
  auto add = [&](double length, double k0, double k1, const std::string& shape) {
    plan += geometry(s, x, y, h, length, shape);
    const double rate = (k1 - k0) / length, h_start = h;
    const Eigen::Vector2d d = simpson_end([&](double u) { return h_start + k0 * u + 0.5 * rate * u * u; }, length);
    x += d.x(), y += d.y(), h += k0 * length + 0.5 * rate * length * length, s += length;
  };
  add(ls, 0, k, "<spiral curvStart=\"0\" curvEnd=\"" + num(k) + "\"/>");
  add(la, k, k, "<arc curvature=\"" + num(k) + "\"/>");
  add(ls, k, 0, "<spiral curvStart=\"" + num(k) + "\" curvEnd=\"0\"/>");
  plan += geometry(s, x, y, h, 20, "<line/>");
  const Network n = net(road("1", s + 20, plan, lanes()));
  const Road& rd = n.roads.front();
  for (std::size_t i = 0; i + 1 < rd.geometries.size(); ++i) {
    const Geometry& next = rd.geometries[i + 1];
    const ReferencePoint end = reference_at(rd, next.s, false);
    EXPECT_LT(std::hypot(end.x - next.x, end.y - next.y), 1e-6) << i;  // well within 1 mm
    EXPECT_NEAR(end.heading, next.heading, 1e-12);
  }
  // The route's curvature is continuous where the road's is.
  const Route route = route_of(n);
  for (double at = 1.0; at < route.length() - 1.0; at += 0.5)
    EXPECT_LT(std::abs(route.at(at + 0.5).curvature - route.at(at).curvature), 0.5 * k / ls + 1e-6);

  const std::string gap = geometry(0, 0, 0, 0, 20, "<line/>") + geometry(20, 20.5, 0, 0, 20, "<line/>");
  const std::string what = expect_input_error([&] { net(road("7", 40, gap, lanes())); });
  EXPECT_NE(what.find("road[id=7]/planView/geometry[s=20]"), std::string::npos) << what;
  EXPECT_NE(what.find("0.5 m"), std::string::npos) << what;
}

TEST(OpenDrive, LaneCentreFromLaneOffsetAndWidths) {
  const std::string right = lane(-1, width(3.0)) + lane(-2, width(4.0)), left = lane(1, width(3.2));
  const std::string offset = "<laneOffset s=\"0\" a=\"0.5\" b=\"0\" c=\"0\" d=\"0\"/>";
  const Network n = net(road("1", 100, geometry(0, 0, 0, 0, 100, "<line/>"), lanes(right, left, offset)));
  const Route r2 = route_of(n, {{}, -2});
  EXPECT_NEAR(r2.at(30).y, 0.5 - 3.0 - 2.0, 1e-12);
  EXPECT_NEAR(r2.at(30).x, 30.0, 1e-9);
  EXPECT_NEAR(r2.lane_width_at(30), 4.0, 1e-12);
  EXPECT_NEAR(r2.y_max_at(30), 2.0 - 0.9 - 0.2, 1e-12);
  // Lane 1 runs the other way: from x = 100 back to 0, centred 0.5 + 1.6 m left of the reference line.
  const Route r1 = route_of(n, {{}, 1});
  EXPECT_NEAR(r1.at(0).x, 100.0, 1e-9);
  EXPECT_NEAR(r1.at(0).y, 2.1, 1e-12);
  EXPECT_NEAR(std::cos(r1.at(10).heading), -1.0, 1e-12);
  // Default: the first right-hand driving lane.
  EXPECT_NEAR(route_of(n).at(50).y, 0.5 - 1.5, 1e-12);
  // A width polynomial: lane -1 widens from 3 m by 1 cm per m.
  const Network wide = net(road("1", 100, geometry(0, 0, 0, 0, 100, "<line/>"), lanes(lane(-1, width(3.0, 0.01)))));
  const Route rw = route_of(wide);
  EXPECT_NEAR(rw.lane_width_at(50.0), 3.5, 0.01);
  EXPECT_NEAR(rw.at(50.0).y, -1.75, 0.01);
}

TEST(OpenDrive, SpeedRecordsInTheirUnits) {
  const std::string plan = geometry(0, 0, 0, 0, 300, "<line/>");
  const std::string speeds =
      "<speed sOffset=\"0\" max=\"20\" unit=\"m/s\"/><speed sOffset=\"100\" max=\"54\" unit=\"km/h\"/>"
      "<speed sOffset=\"200\" max=\"30\" unit=\"mph\"/>";
  const Network n = net(road("1", 300, plan, lanes(lane(-1, width(3.5) + speeds))));
  const Route r = route_of(n);
  EXPECT_NEAR(r.v_max_at(50), 20.0, 1e-12);
  EXPECT_NEAR(r.v_max_at(150), 15.0, 1e-12);
  EXPECT_NEAR(r.v_max_at(250), 30 * 0.44704, 1e-12);
  // Road type speed where the lane has none; the scenario's default where neither has.
  const std::string type = "<type s=\"0\" type=\"rural\"><speed max=\"70\" unit=\"km/h\"/></type>";
  EXPECT_NEAR(route_of(net(road("1", 300, plan, lanes(), "", type))).v_max_at(10), 70 / 3.6, 1e-12);
  EXPECT_NEAR(route_of(net(road("1", 300, plan, lanes()))).v_max_at(10), Scenario{}.v_max, 1e-12);
  // Road type records apply from their s on, in whatever order the file lists them.
  const std::string types =
      "<type s=\"150\" type=\"town\"><speed max=\"30\" unit=\"km/h\"/></type>"
      "<type s=\"0\" type=\"rural\"><speed max=\"70\" unit=\"km/h\"/></type>";
  const Route typed = route_of(net(road("1", 300, plan, lanes(), "", types)));
  EXPECT_NEAR(typed.v_max_at(100), 70 / 3.6, 1e-12);
  EXPECT_NEAR(typed.v_max_at(200), 30 / 3.6, 1e-12);
  const std::string what = expect_input_error([&] {
    net(road("1", 300, plan, lanes(lane(-1, width(3.5) + "<speed sOffset=\"0\" max=\"20\" unit=\"knots\"/>"))));
  });
  EXPECT_NE(what.find("lane[id=-1]/speed@unit"), std::string::npos) << what;
  EXPECT_NE(what.find("knots"), std::string::npos) << what;
}

TEST(OpenDrive, ElevationAndSuperelevationUnderTheLane) {
  const std::string extra =
      "<elevationProfile><elevation s=\"0\" a=\"2\" b=\"0.05\" c=\"0\" d=\"0\"/></elevationProfile>"
      "<lateralProfile><superelevation s=\"0\" a=\"0.04\" b=\"0\" c=\"0\" d=\"0\"/></lateralProfile>";
  const Network n = net(road("1", 100, geometry(0, 0, 0, 0, 100, "<line/>"), lanes(), "", extra));
  const Route r = route_of(n);  // lane -1, centre at t = -1.75
  ASSERT_FALSE(r.flat());
  const Route::SurfacePoint p = r.surface_at(40.0, 0.3);
  EXPECT_NEAR(p.z, surface_height(n.roads.front(), 40.0, -1.75 + 0.3), 1e-9);
  EXPECT_NEAR(p.z, 2 + 0.05 * 40 + (-1.45) * std::tan(0.04), 1e-9);
  EXPECT_NEAR(p.grade, 0.05, 1e-9);
  EXPECT_NEAR(p.dz_doffset, std::tan(0.04), 1e-12);
  EXPECT_NEAR(p.bank, 0.04, 1e-12);
  // Driven backward (lane 1), the grade and the bank change sign.
  const Network two = net(road("1", 100, geometry(0, 0, 0, 0, 100, "<line/>"),
                               lanes(lane(-1, width(3.5)), lane(1, width(3.5))), "", extra));
  const Route back = route_of(two, {{}, 1});
  EXPECT_NEAR(back.surface_at(40.0, 0.0).grade, -0.05, 1e-9);
  EXPECT_NEAR(back.surface_at(40.0, 0.0).bank, -0.04, 1e-12);
  EXPECT_NEAR(back.surface_at(40.0, 0.0).z, surface_height(two.roads.front(), 60.0, 1.75), 1e-9);
}

namespace {
// A → B (road link), B → junction 9 → connecting road C (lane -1) or D (lane -2) → E.
// B is laid out backward (it runs from x = 200 back to x = 100), so the route drives its lane 1.
Network chain() {
  std::string body;
  body += road("A", 100, geometry(0, 0, 0, 0, 100, "<line/>"),
               lanes(lane(-1, width(3.5) + "<link><successor id=\"1\"/></link>")),
               "<successor elementType=\"road\" elementId=\"B\" contactPoint=\"end\"/>");
  body += road("B", 100, geometry(0, 200, 0, kPi, 100, "<line/>"),
               lanes(lane(-1, width(3.5)), lane(1, width(3.5) + "<link><predecessor id=\"1\"/></link>")),
               "<predecessor elementType=\"junction\" elementId=\"9\"/><successor elementType=\"road\" elementId=\"A\" "
               "contactPoint=\"end\"/>");
  body += road("C", 50, geometry(0, 200, 0, 0, 50, "<line/>"), lanes(lane(-1, width(3.5))),
               "<predecessor elementType=\"road\" elementId=\"B\" contactPoint=\"start\"/><successor "
               "elementType=\"road\" elementId=\"E\" contactPoint=\"start\"/>",
               "", "9");
  body += road("D", 50, geometry(0, 200, 0, 0, 50, "<arc curvature=\"-0.01\"/>"), lanes(lane(-1, width(3.5))),
               "<predecessor elementType=\"road\" elementId=\"B\" contactPoint=\"start\"/>", "", "9");
  body += road("E", 80, geometry(0, 250, 0, 0, 80, "<line/>"), lanes(lane(-1, width(3.5))),
               "<predecessor elementType=\"junction\" elementId=\"9\"/>");
  body +=
      "<junction id=\"9\"><connection id=\"0\" incomingRoad=\"B\" connectingRoad=\"C\" "
      "contactPoint=\"start\"><laneLink from=\"1\" to=\"-1\"/></connection>"
      "<connection id=\"1\" incomingRoad=\"B\" connectingRoad=\"D\" contactPoint=\"start\"><laneLink from=\"1\" "
      "to=\"-1\"/></connection></junction>";
  return net(body);
}
}  // namespace

TEST(OpenDrive, ChainsRoadsThroughLinksAndJunctions) {
  const Network n = chain();
  // Default: A, then B (backward, lane 1); the junction offers C and D, so it stops there.
  const Route dflt = route_of(n);
  EXPECT_NEAR(dflt.length(), 200.0, 1e-9);
  EXPECT_NEAR(dflt.at(150).x, 150.0, 1e-9);
  EXPECT_NEAR(dflt.at(150).y, -1.75, 1e-9);  // B's lane 1 is left of B's reference line (heading west): y = -1.75
  // Listed roads, the junction's connecting road C found between B and E.
  const Route listed = route_of(n, {{"A", "B", "E"}, std::nullopt});
  EXPECT_NEAR(listed.length(), 330.0, 1e-9);
  EXPECT_NEAR(listed.at(300).x, 300.0, 1e-9);
  EXPECT_NEAR(listed.at(300).y, -1.75, 1e-9);
  // Through D explicitly: a right curve of radius 100 + 1.75 m.
  const Route via_d = route_of(n, {{"A", "B", "D"}, std::nullopt});
  EXPECT_NEAR(via_d.at(225).curvature, -1.0 / 98.25, 1e-9);

  std::string what = expect_input_error([&] { route_of(n, {{"A", "E"}, std::nullopt}); });
  EXPECT_NE(what.find("does not follow road A"), std::string::npos) << what;
  what = expect_input_error([&] { route_of(n, {{"A", "Z"}, std::nullopt}); });
  EXPECT_NE(what.find("Z"), std::string::npos) << what;
  // Linked roads whose lanes do not meet.
  const Network apart = net(road("P", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes(),
                                 "<successor elementType=\"road\" elementId=\"Q\" contactPoint=\"start\"/>") +
                            road("Q", 50, geometry(0, 50.3, 0, 0, 50, "<line/>"), lanes(),
                                 "<predecessor elementType=\"road\" elementId=\"P\" contactPoint=\"end\"/>"));
  what = expect_input_error([&] { route_of(apart); });
  EXPECT_NE(what.find("road[id=Q]/lane[id=-1]"), std::string::npos) << what;
  EXPECT_NE(what.find("0.3 m"), std::string::npos) << what;
  what = expect_input_error([&] { route_of(n, {{"A"}, 3}); });
  EXPECT_NE(what.find("lane"), std::string::npos) << what;
}

// OpenDRIVE 1.7 direct junctions (linkedRoad, no connecting road) are followed as
// links; a junction the route does not use may be broken without refusing the file
// (a direct junction refused every road: "connection@connectingRoad: is missing").
TEST(OpenDrive, DirectJunctionsAreFollowedAndBrokenOnesOnlyRefuseTheirRoutes) {
  const std::string to_j = "<successor elementType=\"junction\" elementId=\"8\"/>";
  const std::string from_j = "<predecessor elementType=\"junction\" elementId=\"8\"/>";
  const std::string body =
      road("A", 100, geometry(0, 0, 0, 0, 100, "<line/>"), lanes(), to_j) +
      road("B", 100, geometry(0, 100, 0, 0, 100, "<line/>"), lanes(), from_j) +
      road("C", 50, geometry(0, 0, 50, 0, 50, "<line/>"), lanes(),
           "<successor elementType=\"junction\" elementId=\"9\"/>") +
      "<junction id=\"8\" type=\"direct\"><connection id=\"0\" incomingRoad=\"A\" linkedRoad=\"B\" "
      "contactPoint=\"start\"><laneLink from=\"-1\" to=\"-1\"/><laneLink from=\"-2\" to=\"-2\"/></connection>"
      "</junction>"
      "<junction id=\"9\"><connection id=\"0\" incomingRoad=\"C\" contactPoint=\"start\"><laneLink from=\"-1\" "
      "to=\"-1\"/></connection></junction>";
  const Network n = net(body);
  EXPECT_TRUE(n.find_junction("8")->direct);
  const Route through = route_of(n, {{"A", "B"}, std::nullopt});
  EXPECT_NEAR(through.length(), 200.0, 1e-9);
  EXPECT_NEAR(through.at(150).x, 150.0, 1e-9);
  EXPECT_NEAR(route_of(n).length(), 200.0, 1e-9);  // followed by default too
  // Junction 9 lacks its connecting road: road C alone is fine; a route that needs the junction is refused.
  std::string what = expect_input_error([&] { route_of(n, {{"C", "A"}, std::nullopt}); });
  EXPECT_NE(what.find("junction[id=9]/connection[id=0]@connectingRoad: is missing"), std::string::npos) << what;
  EXPECT_NEAR(route_of(n, {{"C"}, std::nullopt}).length(), 50.0, 1e-9);
}

// The route's heading is continuous and starts in [-pi, pi]: two laps of a circle
// whose second geometry states its hdg 4 pi on, and a lane driven against s whose
// heading starts at the reference's + pi (route.csv jumped 0 -> 12.565 rad, and a
// lane started at 9.42 rad).
TEST(OpenDrive, RouteHeadingIsContinuousFromAStartWithinPi) {
  const double r = 50.0, lap = 2.0 * M_PI * r;
  const std::string arc = "<arc curvature=\"" + num(1.0 / r) + "\"/>";
  const std::string laps = geometry(0, 0, 0, 0, lap, arc) + geometry(lap, 0, 0, 4.0 * M_PI, lap, arc);
  const Route circle = route_of(net(road("1", 2.0 * lap, laps, lanes())));
  const auto check_continuous = [](const Route& route, const char* what) {
    const auto& st = route.stations();
    EXPECT_LE(std::abs(st.front().centre.heading), M_PI) << what;
    for (std::size_t k = 1; k < st.size(); ++k) {
      const double ds = st[k].s - st[k - 1].s, turn = st[k].centre.heading - st[k - 1].centre.heading;
      EXPECT_NEAR(turn, 0.5 * (st[k].centre.curvature + st[k - 1].centre.curvature) * ds, 1e-6) << what << " " << k;
    }
  };
  check_continuous(circle, "two laps");
  EXPECT_NEAR(circle.stations().back().centre.heading - circle.stations().front().centre.heading, 4.0 * M_PI,
              1e-6);  // two whole turns, not folded
  const Route backward = route_of(
      net(road("1", 100, geometry(0, 0, 0, 3.0, 100, "<line/>"), lanes(lane(-1, width(3.5)), lane(1, width(3.5))))),
      {{}, 1});
  check_continuous(backward, "lane 1");
  EXPECT_NEAR(backward.stations().front().centre.heading, 3.0 + M_PI - 2.0 * M_PI, 1e-12);
}

// A lane's records are evaluated on their own side of each record start: a cubic
// taper (3 -> 5 m over 30 m) on the left lane, driven against s, lies where its
// widths put it, as on the right lane (the left lane took the next record's cubic on
// each piece before a record start: 3.55 cm off); and a straight lane whose laneOffset
// record starts with a section has no curvature there (|k| was 0.0042 1/m).
TEST(OpenDrive, RecordsAreReadOnTheirSideOfEachRecordStart) {
  const double c = 3.0 * 2.0 / (30.0 * 30.0), d = -2.0 * 2.0 / (30.0 * 30.0 * 30.0);
  const std::string taper =
      "<width sOffset=\"0\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/><width sOffset=\"40\" a=\"3\" b=\"0\" "
      "c=\"" +
      num(c) + "\" d=\"" + num(d) + "\"/><width sOffset=\"70\" a=\"5\" b=\"0\" c=\"0\" d=\"0\"/>";
  const auto width_at = [&](double s) {
    const double u = std::clamp(s - 40.0, 0.0, 30.0);
    return 3.0 + c * u * u + d * u * u * u;
  };
  const std::string line = geometry(0, 0, 0, 0, 100, "<line/>");
  const Network n = net(road("1", 100, line, lanes(lane(-1, taper), lane(1, taper))));
  for (const int id : {1, -1}) {
    const Route route = route_of(n, {{}, id});
    double worst = 0.0;
    for (const auto& st : route.stations())
      worst = std::max(worst, std::abs(st.centre.y - (id > 0 ? 1.0 : -1.0) * 0.5 * width_at(st.centre.x)));
    EXPECT_LT(worst, 1e-3) << "lane " << id;
  }
  // A straight lane centre at y = -1.75 from a rising laneOffset and a widening lane,
  // then a flat offset and a wider lane in a section starting with the offset's next
  // record: before the fix the piece before s = 50 mixed the new offset with the old width.
  const std::string offset =
      "<laneOffset s=\"0\" a=\"0\" b=\"0.02\" c=\"0\" d=\"0\"/><laneOffset s=\"50\" a=\"1\" "
      "b=\"0\" c=\"0\" d=\"0\"/>";
  const std::string two_sections = "<lanes>" + offset +
                                   "<laneSection s=\"0\"><center><lane id=\"0\" type=\"none\"/></center><right>" +
                                   lane(-1, width(3.5, 0.04)) +
                                   "</right></laneSection><laneSection s=\"50\"><center><lane id=\"0\" "
                                   "type=\"none\"/></center><right>" +
                                   lane(-1, width(5.5)) + "</right></laneSection></lanes>";
  const Route straight = route_of(net(road("1", 100, line, two_sections)));
  for (const auto& st : straight.stations()) {
    EXPECT_NEAR(st.centre.curvature, 0.0, 1e-9) << st.s;
    EXPECT_NEAR(st.centre.y, -1.75, 1e-9) << st.s;
  }
}

TEST(OpenDrive, BadFilesNameTheElement) {
  std::string what = expect_input_error([] { parse_network("<OpenDRIVE><road id=\"1\"></OpenDRIV>", "bad.xodr"); });
  EXPECT_NE(what.find("bad.xodr"), std::string::npos) << what;
  EXPECT_NE(what.find("malformed XML"), std::string::npos) << what;
  // A link to a road the file does not have, met when the route follows it.
  const Network dangling = net(road("1", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes(),
                                    "<successor elementType=\"road\" elementId=\"42\" contactPoint=\"start\"/>"));
  what = expect_input_error([&] { route_of(dangling); });
  EXPECT_NE(what.find("road[id=1]/link/successor"), std::string::npos) << what;
  EXPECT_NE(what.find("42"), std::string::npos) << what;
  // A lane narrower than the car and its margins.
  const Network narrow = net(road("5", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes(lane(-1, width(2.0)))));
  what = expect_input_error([&] { route_of(narrow); });
  EXPECT_NE(what.find("road[id=5]/lane[id=-1]"), std::string::npos) << what;
  EXPECT_NE(what.find("narrower"), std::string::npos) << what;
  what = expect_input_error([] { net(road("1", 50, geometry(0, 0, 0, 0, 50, "<clothoid/>"), lanes())); });
  EXPECT_NE(what.find("geometry[s=0]"), std::string::npos) << what;
  what = expect_input_error([] { net(road("1", 50, geometry(0, 0, 0, 0, 50, "<arc curvature=\"x\"/>"), lanes())); });
  EXPECT_NE(what.find("arc@curvature"), std::string::npos) << what;
  // Two roads with one id (found through the id index, not by comparing every pair).
  const std::string one = road("7", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes());
  what = expect_input_error([&] { net(road("3", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes()) + one + one); });
  EXPECT_NE(what.find("road@id = 7: is used by two roads"), std::string::npos) << what;
}

// Values no road has are refused naming the element, with the limits of JSON roads
// where those have one: they were accepted and gave NaN quaternions, a route.csv of
// -nan, stations collapsed onto one point, or a 150 km route from a 100 m road.
TEST(OpenDrive, ValuesBeyondAnyRoadAreRefusedNamingTheElement) {
  const std::string line = geometry(0, 0, 0, 0, 100, "<line/>");
  const struct {
    std::string xml, names;
  } cases[] = {
      {road("1", 100, line, lanes(), "",
            "<elevationProfile><elevation s=\"0\" a=\"0\" b=\"1e300\" c=\"0\" d=\"0\"/></elevationProfile>"),
       "elevationProfile/elevation[s=0]"},
      {road("1", 100, line, lanes(), "",
            "<lateralProfile><superelevation s=\"0\" a=\"1e300\" b=\"0\" c=\"0\" d=\"0\"/></lateralProfile>"),
       "lateralProfile/superelevation[s=0]"},
      {road("1", 100, geometry(0, 0, 0, 0, 100, "<poly3 a=\"0\" b=\"0\" c=\"1e200\" d=\"1e200\"/>"), lanes()),
       "planView/geometry[s=0]/poly3"},
      {road("1", 100, geometry(0, 1e17, 0, 0, 100, "<line/>"), lanes()), "planView/geometry[s=0]@x"},
      {road("1", 100, line, lanes(lane(-1, "<width sOffset=\"0\" a=\"1e300\" b=\"0\" c=\"0\" d=\"0\"/>"))),
       "lane[id=-1]/width[s=0]"},
      {road("1", 100, line,
            "<lanes><laneSection s=\"-150000\"><center><lane id=\"0\" type=\"none\"/></center><right>" +
                lane(-1, width(3.5)) + "</right></laneSection></lanes>"),
       "laneSection@s"},
      {road("1", 100, line, lanes(lane(-1, width(3.5) + "<speed sOffset=\"0\" max=\"1e-300\" unit=\"m/s\"/>"))),
       "lane[id=-1]/speed@max"},
      {road("1", 1e300, line, lanes()), "road[id=1]@length"},
  };
  for (const auto& c : cases) {
    const std::string what = expect_input_error([&] { net(c.xml); });
    EXPECT_NE(what.find(c.names), std::string::npos) << c.names << ": " << what;
  }
  // Within the limits: a 25 % grade and a 10 deg bank are read.
  EXPECT_NO_THROW(net(road("1", 100, line, lanes(), "",
                           "<elevationProfile><elevation s=\"0\" a=\"0\" b=\"0.25\" c=\"0\" d=\"0\"/>"
                           "</elevationProfile><lateralProfile><superelevation s=\"0\" a=\"0.17\" b=\"0\" c=\"0\" "
                           "d=\"0\"/></lateralProfile>")));
}

TEST(OpenDrive, BuiltInExitRampJoinsAndHasWhatItPromises) {
  const Scenario sc = load_scenario("exit-ramp");
  const Route route(sc);
  // Consecutive pieces start where the previous ends (to well within 1 mm).
  double s = 0.0, worst = 0.0;
  for (std::size_t i = 0; i + 1 < sc.primitives.size(); ++i) {
    s += sc.primitives[i].length;
    const CentrePoint end = route.at(s - 1e-9), start = route.at(s + 1e-9);
    worst = std::max(worst, std::hypot(end.x - start.x, end.y - start.y));
  }
  EXPECT_LT(worst, 1e-3);
  bool spiral = false;
  for (const Primitive& p : sc.primitives) spiral |= p.kind == Primitive::Kind::spiral;
  EXPECT_TRUE(spiral);
  EXPECT_NEAR(route.lane_width_at(10.0), 3.75, 1e-9);
  EXPECT_NEAR(route.lane_width_at(route.length() - 300.0), 3.25, 1e-9);
  double min_grade = 0, max_grade = 0, max_bank = 0;
  for (double at = 0; at < route.length(); at += 1.0) {
    const Route::SurfacePoint p = route.surface_at(at, 0.0);
    min_grade = std::min(min_grade, p.grade), max_grade = std::max(max_grade, p.grade),
    max_bank = std::max(max_bank, p.bank);
  }
  // The lane centre's grade: the road's (-4 %, +3 %) plus the banking's rise at its offset.
  EXPECT_LT(min_grade, -0.04 + 1e-3);
  EXPECT_GT(min_grade, -0.06);
  EXPECT_NEAR(max_grade, 0.03, 2e-3);
  EXPECT_NEAR(max_bank, 0.06, 1e-6);
  const std::string table =
      describe_roads(read_network(std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr"));
  EXPECT_NE(table.find("exit ramp"), std::string::npos) << table;
}

TEST(Scenarios, JsonSpiralIsAClothoid) {
  const nlohmann::json j = {
      {"name", "c"},
      {"start", {{"x", 0.0}, {"y", 0.0}, {"heading_deg", 0.0}}},
      {"station_spacing", 2.0},
      {"initial_speed_kmh", 36},
      {"segments",
       {{{"type", "line"}, {"length", 20}},
        {{"type", "spiral"}, {"length", 40}, {"curvature_start", 0.0}, {"curvature_end", 0.02}},
        {{"type", "arc"}, {"radius", 50}, {"angle_deg", 30}},
        {{"type", "spiral"}, {"length", 40}, {"curvature_start", 0.02}, {"curvature_end", 0.0}}}}};
  const Route r(parse_scenario(j, "c.json"));
  const Eigen::Vector2d d = simpson_end([](double u) { return 0.5 * 0.02 / 40 * u * u; }, 40.0);
  EXPECT_NEAR(r.at(60).x, 20 + d.x(), 1e-9);
  EXPECT_NEAR(r.at(60).y, d.y(), 1e-9);
  EXPECT_NEAR(r.at(40).curvature, 0.01, 1e-12);
  EXPECT_NEAR(r.at(60).heading, 0.4, 1e-12);
  const RouteSummary sum = r.summary();
  ASSERT_EQ(sum.left_turns, 1);  // clothoid, arc, clothoid: one turn
  EXPECT_NEAR(sum.turns.front().angle, 0.4 + 30 * kPi / 180 + 0.4, 1e-9);
  EXPECT_NEAR(sum.min_radius, 50.0, 1e-9);
  nlohmann::json bad = j;
  bad["segments"][1]["curvature_end"] = 1.0;
  EXPECT_THROW(parse_scenario(bad, "c.json"), InputError);
}

TEST(Scenarios, JsonGradeAndBankMakeASurface) {
  nlohmann::json j = {{"name", "g"},
                      {"start", {{"x", 0.0}, {"y", 0.0}, {"heading_deg", 0.0}}},
                      {"station_spacing", 2.0},
                      {"initial_speed_kmh", 36},
                      {"lane_taper_length", 20},
                      {"segments",
                       {{{"type", "line"}, {"length", 100}},
                        {{"type", "line"}, {"length", 100}, {"grade_percent", 5}, {"bank_deg", 3}},
                        {{"type", "line"}, {"length", 100}}}}};
  const Route r(parse_scenario(j, "g.json"));
  ASSERT_FALSE(r.flat());
  EXPECT_NEAR(r.surface_at(50, 0).z, 0.0, 1e-12);
  EXPECT_NEAR(r.surface_at(150, 0).grade, 0.05, 1e-12);
  EXPECT_NEAR(r.surface_at(150, 1.0).z - r.surface_at(150, 0).z, std::tan(3 * kPi / 180), 1e-12);
  EXPECT_NEAR(r.surface_at(250, 0).z, 5.0, 1e-9);  // 100 m at 5 %, ramps included
  EXPECT_NEAR(r.surface_at(250, 0).grade, 0.0, 1e-12);
  for (double s = 85; s < 115; s += 0.5)  // the grade changes continuously through the ramp
    EXPECT_LT(std::abs(r.surface_at(s + 0.5, 0).grade - r.surface_at(s, 0).grade), 0.05 / 20 * 0.5 + 1e-12);
  j["segments"][0]["grade_percent"] = 40;
  EXPECT_THROW(parse_scenario(j, "g.json"), InputError);
}

TEST(Scenarios, ScenarioRefRoundTrips) {
  const ScenarioRef ref = parse_scenario_ref("town.xodr#road=12,7,31&lane=-1");
  EXPECT_EQ(ref.name_or_path, "town.xodr");
  EXPECT_EQ(ref.selection.roads, (std::vector<std::string>{"12", "7", "31"}));
  EXPECT_EQ(ref.selection.lane, -1);
  EXPECT_EQ(to_string(ref), "town.xodr#road=12,7,31&lane=-1");
  EXPECT_EQ(to_string(parse_scenario_ref("a12-exit")), "a12-exit");
  EXPECT_THROW(parse_scenario_ref("x.xodr#lane=0"), InputError);
  EXPECT_THROW(parse_scenario_ref("x.xodr#road=1,,2"), InputError);
  EXPECT_THROW(parse_scenario_ref("x.xodr#speed=3"), InputError);
  EXPECT_THROW(load_scenario("a12-exit#lane=-1"), InputError);  // not an OpenDRIVE road
}

// The lane centre's heading and curvature formulas (offset curve with varying
// t) against the geometry of the sampled positions themselves: chord
// direction and the curvature of the circle through three neighbours.
TEST(OpenDrive, LaneCentreHeadingAndCurvatureMatchItsPositions) {
  const std::string plan = geometry(0, 0, 0, 0.1, 200, "<spiral curvStart=\"0.002\" curvEnd=\"-0.012\"/>");
  const std::string offset = "<laneOffset s=\"0\" a=\"-0.5\" b=\"0.004\" c=\"0\" d=\"0\"/>";
  const std::string w = "<width sOffset=\"0\" a=\"3.5\" b=\"0.001\" c=\"0.00004\" d=\"-0.0000002\"/>";
  for (int lane_id : {-2, 1}) {
    const Network n = net(road("1", 200, plan, lanes(lane(-1, width(3.2)) + lane(-2, w), lane(1, w), offset)));
    Scenario sc;
    sc.source = "t", sc.name = "t";
    import_route(n, {{}, lane_id}, sc);
    const auto& p = sc.primitives;
    ASSERT_GT(p.size(), 50u);
    double worst_heading = 0, worst_curvature = 0;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      const Eigen::Vector2d a(p[i - 1].start->x, p[i - 1].start->y), b(p[i].start->x, p[i].start->y),
          c(p[i + 1].start->x, p[i + 1].start->y);
      const Eigen::Vector2d chord = c - a;
      const double heading = std::atan2(chord.y(), chord.x());
      worst_heading = std::max(worst_heading, std::abs(std::remainder(heading - p[i].start->heading, 2 * kPi)));
      // Signed curvature of the circle through a, b, c.
      const Eigen::Vector2d ab = b - a, bc = c - b;
      const double cross = ab.x() * bc.y() - ab.y() * bc.x();
      const double menger = 2.0 * cross / (ab.norm() * bc.norm() * chord.norm());
      worst_curvature = std::max(worst_curvature, std::abs(menger - p[i].curvature));
    }
    EXPECT_LT(worst_heading, 1e-4) << lane_id;    // the chord's own error k' h^2 / 6 = 4.7e-5 for h = 2 m
    EXPECT_LT(worst_curvature, 2e-5) << lane_id;  // O(h k'), k' = 7e-5 1/m^2
    // Piece lengths: the arc length of the positions, nearly the chord over 2 m.
    for (std::size_t i = 0; i + 1 < p.size(); ++i)
      EXPECT_NEAR(p[i].length, std::hypot(p[i + 1].start->x - p[i].start->x, p[i + 1].start->y - p[i].start->y), 1e-4);
  }
}

namespace {
// Every attribute of every element of an XML tree, in document order.
void attributes_of(const pugi::xml_node& node, std::vector<pugi::xml_attribute>& out,
                   std::vector<pugi::xml_node>& elements) {
  for (const pugi::xml_node& child : node.children()) {
    if (child.type() != pugi::node_element) continue;
    elements.push_back(child);
    for (const pugi::xml_attribute& a : child.attributes()) out.push_back(a);
    attributes_of(child, out, elements);
  }
}
}  // namespace

// Seeded random mutation of the built-in OpenDRIVE road (values, removed
// attributes and elements, duplicated elements): every mutant gives a valid
// route or an InputError, never another exception, a crash or a hang.
TEST(OpenDrive, RandomMutationsGiveARouteOrAnInputError) {
  std::ifstream in(std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr");
  const std::string original((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::mt19937 rng(20261213);
  const char* values[] = {"0", "-1",    "1e300", "-1e300", "nan",    "inf",    "text",
                          "",  "1e-12", "7",     "-3.75",  "100000", "2.5e-3", "end"};
  int routes = 0, errors = 0;
  const int mutants = std::getenv("CALMRIDE_MUTANTS") ? std::atoi(std::getenv("CALMRIDE_MUTANTS")) : 400;
  for (int mutant = 0; mutant < mutants; ++mutant) {
    pugi::xml_document doc;
    ASSERT_TRUE(doc.load_string(original.c_str()));
    std::vector<pugi::xml_attribute> attrs;
    std::vector<pugi::xml_node> elements;
    attributes_of(doc, attrs, elements);
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits && !attrs.empty(); ++e) {
      switch (rng() % 4) {
        case 0:
        case 1:
          attrs[rng() % attrs.size()].set_value(values[rng() % std::size(values)]);
          break;
        case 2: {
          pugi::xml_attribute a = attrs[rng() % attrs.size()];
          a.set_name(("x-" + std::string(a.name())).c_str());  // as if removed (and unknown)
          break;
        }
        default: {
          pugi::xml_node n = elements[rng() % elements.size()];
          if (rng() % 2)
            n.parent().insert_copy_after(n, n);
          else
            n.parent().remove_child(n);
          attrs.clear(), elements.clear();
          attributes_of(doc, attrs, elements);
        }
      }
    }
    std::ostringstream xml;
    doc.save(xml);
    try {
      Scenario s;
      s.source = "mutant.xodr", s.name = "m";
      import_route(parse_network(xml.str(), "mutant.xodr"), {{"1", "4", "5"}, -2}, s);
      s.initial_speed = std::min(20.0, s.primitives.front().v_max.value_or(s.v_max));
      const Route route(std::move(s));
      EXPECT_TRUE(std::isfinite(route.length()) && route.length() > 0.0);
      for (const Station& st : route.stations())
        ASSERT_TRUE(std::isfinite(st.centre.x) && std::isfinite(st.centre.curvature)) << xml.str();
      ++routes;
    } catch (const InputError& e) {
      EXPECT_FALSE(std::string(e.what()).empty());
      ++errors;
    }
  }
  EXPECT_GT(routes, 20);
  EXPECT_GT(errors, 20);
}

// Every lane's edges in one walk per side (the drawing's) against the lane-by-lane
// walk from the centre: gaps in the numbering, a repeated id, border records,
// both sides, a lane offset.
TEST(OpenDrive, AllLaneEdgesInOneWalkMatchLaneByLane) {
  const std::string border = "<border sOffset=\"0\" a=\"-9\" b=\"0.01\" c=\"0\" d=\"0\"/>";
  const std::string right = lane(-1, width(3.5, 0.01)) + lane(-3, width(3.0)) + lane(-4, border) + lane(-3, width(9.0));
  const std::string left = lane(2, width(2.5)) + lane(1, width(3.25, -0.002));
  const std::string offset = "<laneOffset s=\"0\" a=\"0.3\" b=\"0.001\" c=\"0\" d=\"0\"/>";
  const Network n = net(road("1", 100.0, geometry(0, 0, 0, 0, 100.0, "<line/>"), lanes(right, left, offset)));
  const Road& r = n.roads.front();
  const LaneSection& sec = r.sections.front();
  ASSERT_EQ(sec.lanes.size(), 6u);
  for (double s : {0.0, 37.5, 100.0}) {
    const std::vector<LaneEdges> all = all_lane_edges(r, sec, s);
    for (std::size_t k = 0; k < sec.lanes.size(); ++k) {
      const LaneEdges one = lane_edges(r, sec, sec.lanes[k].id, s);
      for (const auto& [a, b] : {std::pair{all[k].inner, one.inner}, std::pair{all[k].outer, one.outer}}) {
        EXPECT_EQ(a.v, b.v) << "lane " << sec.lanes[k].id << " at s = " << s;
        EXPECT_EQ(a.d1, b.d1);
        EXPECT_EQ(a.d2, b.d2);
      }
    }
  }
  // The file's order: left 2, 1, then right -1, -3, -4, -3.
  EXPECT_EQ(sec.lane(-3), &sec.lanes[3]);  // the first of a repeated id
  EXPECT_EQ(sec.lane(-2), nullptr);
  EXPECT_EQ(sec.lane(2), &sec.lanes[0]);
}

namespace {
// 1 - h(u), h the quintic smoothstep: the transition's independent reference.
double fade(double u) { return 1.0 - u * u * u * (10.0 - 15.0 * u + 6.0 * u * u); }

// The transition length the description states ("... over s = FROM-TO").
double stated_length(const std::string& description) {
  const std::size_t over = description.rfind(" over s = ");
  if (over == std::string::npos) return 0.0;
  std::size_t used = 0;
  const double from = std::stod(description.substr(over + 10), &used);
  return std::stod(description.substr(over + 11 + used)) - from;
}
}  // namespace

// A lane width step (3 -> 5 m at s = 35) moved route.csv 1 m sideways between two
// stations while heading and curvature showed nothing. The lane centre now follows a
// stated smooth transition on the wider side of the step, of the length that keeps
// its added curvature within 0.002 1/m, inside the lane: on either side of the road.
TEST(OpenDrive, ALaneWidthStepBecomesAStatedSmoothTransition) {
  const std::string step = width(3.0) + width(5.0, 0.0, 35.0);
  const Network n = net(road("1", 200, geometry(0, 0, 0, 0, 200, "<line/>"), lanes(lane(-1, step), lane(1, step))));
  for (const int id : {-1, 1}) {
    const Route route = route_of(n, {{}, id});  // continuous: route_of checks the invariant
    const double length = stated_length(route.scenario().description);
    EXPECT_NEAR(length, std::sqrt(10.0 / std::sqrt(3.0) / 0.002), 0.02 * 53.73) << route.scenario().description;
    const double side = id > 0 ? 1.0 : -1.0;
    for (const auto& st : route.stations()) {
      const double x = st.centre.x, u = std::clamp((x - 35.0) / length, 0.0, 1.0);
      const double expected = side * (x < 35.0 ? 1.5 : 2.5 - fade(u));
      EXPECT_NEAR(st.centre.y, expected, 2e-3) << "lane " << id << " x " << x;
      EXPECT_LE(std::abs(st.centre.curvature), 0.002 + 1e-6) << x;
      // The car and its margins stay within the file's lane edges (but for the
      // Route's linear width taper across the transition's last joint: 0.03 mm).
      const double outer = x < 35.0 ? 3.0 : 5.0, half = st.y_max + 0.9 + 0.2;
      EXPECT_GE(std::abs(st.centre.y) - half, -1e-4) << x;
      EXPECT_LE(std::abs(st.centre.y) + half, outer + 1e-4) << x;
    }
  }
  // A kink (laneOffset's slope steps by 0.05) is smoothed the same way.
  const std::string kink =
      "<laneOffset s=\"0\" a=\"0\" b=\"0\" c=\"0\" d=\"0\"/><laneOffset s=\"60\" a=\"0\" b=\"0.05\" c=\"0\" d=\"0\"/>";
  const Route kinked =
      route_of(net(road("1", 400, geometry(0, 0, 0, 0, 400, "<line/>"), lanes(lane(-1, width(3.5)), "", kink))));
  const std::string& said = kinked.scenario().description;
  EXPECT_NE(said.find("steps smoothed: road 1 s=60: kink 0.05 rad over s = 1.7-118.3"), std::string::npos)
      << said;  // half the kink on each side
}

// Steps no transition can smooth inside the lane are refused naming the record.
TEST(OpenDrive, StepsWithoutRoomForATransitionAreRefusedNamingTheRecord) {
  // A 1 m shift of a lane as wide on both sides: 1 m of 3 m is left to the 2.2 m car.
  const std::string shift =
      "<laneOffset s=\"0\" a=\"0\" b=\"0\" c=\"0\" d=\"0\"/><laneOffset s=\"50\" a=\"1\" b=\"0\" c=\"0\" d=\"0\"/>";
  std::string what = expect_input_error([&] {
    route_of(net(road("1", 200, geometry(0, 0, 0, 0, 200, "<line/>"), lanes(lane(-1, width(3)), "", shift))));
  });
  EXPECT_NE(what.find("road[id=1]/lanes/laneOffset[s=50] = t -1.5 -> -0.5 m: steps the centre of lane -1"),
            std::string::npos)
      << what;
  // A widening step on a road too short for the 54 m transition on either side.
  const std::string step = width(3.0) + width(5.0, 0.0, 20.0);
  what = expect_input_error(
      [&] { route_of(net(road("2", 40, geometry(0, 0, 0, 0, 40, "<line/>"), lanes(lane(-1, step))))); });
  EXPECT_NE(what.find("road[id=2]/lanes/laneSection[s=0]/lane[id=-1]/width[sOffset=20]"), std::string::npos) << what;
  EXPECT_NE(what.find("fits the road's length"), std::string::npos) << what;
}

// Messages say what a number is and which lane the user asked for: a width is called
// a width; a left lane (driven against s) is looked for in the last lane section; a
// lane met further along names the lane the route started in.
TEST(OpenDrive, MessagesNameTheQuantityAndTheLaneAsked) {
  const Network narrow = net(road("5", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes(lane(-1, width(2.0)))));
  std::string what = expect_input_error([&] { route_of(narrow); });
  EXPECT_NE(what.find("road[id=5]/lane[id=-1] at s=1 = width 2 m: the lane is narrower"), std::string::npos) << what;
  // Lane 2 exists only in the last of two sections: it is where a left lane starts.
  const std::string two_sections = "<lanes><laneSection s=\"0\"><left>" + lane(1, width(3.5)) +
                                   "</left><center><lane id=\"0\" type=\"none\"/></center><right>" +
                                   lane(-1, width(3.5)) + "</right></laneSection><laneSection s=\"50\"><left>" +
                                   lane(1, width(3.5)) + lane(2, width(3.5)) +
                                   "</left><center><lane id=\"0\" type=\"none\"/></center><right>" +
                                   lane(-1, width(3.5)) + "</right></laneSection></lanes>";
  const Network left = net(road("6", 100, geometry(0, 0, 0, 0, 100, "<line/>"), two_sections));
  what = expect_input_error([&] { route_of(left, {{}, 2}); });
  EXPECT_NE(what.find("the lane does not continue into this lane section; the route started in lane 2 of road 6 "
                      "(--lane)"),
            std::string::npos)
      << what;
  what = expect_input_error([&] { route_of(left, {{}, -2}); });
  EXPECT_NE(what.find("lane = -2: is not a lane of road 6's first lane section"), std::string::npos) << what;
  what = expect_input_error([&] {
    route_of(net(road("7", 100, geometry(0, 0, 0, 0, 100, "<line/>"), lanes())), {{}, 3});
  });
  EXPECT_NE(what.find("is not a lane of road 7's last lane section, where the route (driven against s"),
            std::string::npos)
      << what;
  // A chain error names the lane the route started in besides the one it reached.
  what = expect_input_error([&] { route_of(chain(), {{"A", "E"}, std::nullopt}); });
  EXPECT_NE(what.find("does not follow road A in lane -1 (it leads to B); the route started in lane -1 of road A (its "
                      "first right-hand driving lane)"),
            std::string::npos)
      << what;
}

// The header's offset places the file's frame in the georeferenced one: the route
// keeps the file's coordinates (what the offset is for: small numbers) and carries
// the frame, whose to_map turns by hdg and then moves by (x, y).
TEST(OpenDrive, HeaderOffsetAndGeoReferenceAreTheRoutesMapFrame) {
  const std::string body = road("1", 100, geometry(0, 10, 20, 0, 100, "<line/>"), lanes());
  const std::string xml =
      "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"><geoReference>"
      "<![CDATA[+proj=utm +zone=32 +datum=WGS84]]></geoReference><offset x=\"500000\" "
      "y=\"5700000\" z=\"3\" hdg=\"1.5707963267948966\"/></header>" +
      body + "</OpenDRIVE>";
  const Route route = route_of(parse_network(xml, "geo.xodr"));
  ASSERT_TRUE(route.scenario().map_frame);
  const auto& frame = *route.scenario().map_frame;
  EXPECT_EQ(frame.geo_reference, "+proj=utm +zone=32 +datum=WGS84");
  EXPECT_NEAR(route.stations().front().centre.x, 10.0, 1e-12);  // the file's frame
  const Pose2 start = frame.to_map({10.0, 18.25, 0.0});         // a quarter turn: (x, y) -> (-y, x)
  EXPECT_NEAR(start.x, 500000.0 - 18.25, 1e-9);
  EXPECT_NEAR(start.y, 5700000.0 + 10.0, 1e-9);
  EXPECT_NEAR(start.heading, 0.5 * kPi, 1e-12);
  EXPECT_FALSE(route_of(net(body)).scenario().map_frame);  // no header offset, no geoReference
}

// The transition's slope and curvature against central finite differences of its
// value, on both sides and for a step with a kink; it meets the jump at the step and
// vanishes with both derivatives at its far end.
TEST(OpenDrive, TransitionDerivativesMatchFiniteDifferences) {
  using calmride::scenarios::internal::LaneTransition;
  for (const int side : {1, -1}) {
    const LaneTransition t{40.0, 30.0, side, {0.7, -0.02, 0.0}};
    const double h = 1e-4;
    for (double x = 0.5; x < 30.0; x += 0.73) {
      const double s = 40.0 + side * x;
      const double v = t.correction(s, true).v, plus = t.correction(s + h, true).v, minus = t.correction(s - h, true).v;
      EXPECT_NEAR(t.correction(s, true).d1, (plus - minus) / (2 * h), 1e-7) << side << " " << x;
      EXPECT_NEAR(t.correction(s, true).d2, (plus - 2 * v + minus) / (h * h), 1e-5) << side << " " << x;
    }
    const bool own_side = side > 0;
    EXPECT_NEAR(t.correction(40.0, own_side).v, 0.7, 1e-15);
    EXPECT_NEAR(t.correction(40.0, own_side).d1, -0.02, 1e-15);
    EXPECT_EQ(t.correction(40.0, !own_side).v, 0.0);  // the other side of the step is the file's
    const auto far = t.correction(40.0 + side * (30.0 - 1e-6), true);
    EXPECT_NEAR(far.v, 0.0, 1e-12);
    EXPECT_NEAR(far.d1, 0.0, 1e-9);
    EXPECT_NEAR(far.d2, 0.0, 1e-6);
  }
}

// One road that cannot be read (here a zero-length geometry, as SUMO writes for a
// 0.1 m junction road) refused a whole file of 430 lanes; it now refuses only the
// routes that need it, and a file none of whose roads can be used is refused at once.
TEST(OpenDrive, ABrokenRoadRefusesOnlyTheRoutesThatNeedIt) {
  const std::string good = road("1", 50, geometry(0, 0, 0, 0, 50, "<line/>"), lanes());
  const std::string broken = road("2", 0.1, geometry(0, 50, 0, 0, 0, "<line/>"), lanes());
  const Network n = net(good + broken);
  EXPECT_NEAR(route_of(n, {{"1"}, std::nullopt}).length(), 50.0, 1e-9);
  ASSERT_TRUE(n.roads.back().problem);
  const std::string what = expect_input_error([&] { route_of(n, {{"2"}, std::nullopt}); });
  EXPECT_NE(what.find("road[id=2]/planView/geometry[s=0]@length = 0: must be positive (the route needs road 2)"),
            std::string::npos)
      << what;
  EXPECT_NE(describe_roads(n).find("2  cannot be used: test.xodr: road[id=2]/planView/geometry[s=0]@length"),
            std::string::npos)
      << describe_roads(n);
  const std::string only = expect_input_error([&] { net(broken); });
  EXPECT_NE(only.find("road[id=2]/planView/geometry[s=0]@length = 0"), std::string::npos) << only;
}

// A tight junction U-turn as SUMO writes it (one normalized paramPoly3 of 9.4 m):
// its curvature is far from linear in s, so a 2 m clothoid piece ended 0.015 rad off
// the next piece's exact start. Pieces are halved until they meet. The lane SUMO puts
// 4.8 m inside the turn would turn on a 1.58 m radius, under half its width: refused.
TEST(OpenDrive, PiecesOfATightParamPoly3MeetTheLaneCentre) {
  const std::string uturn =
      "<paramPoly3 aU=\"0\" bU=\"14.31083506\" cU=\"-11.44866804\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"5.72433402\" "
      "dV=\"0\" pRange=\"normalized\"/>";
  const std::string plan = geometry(0, 130.4, 243.2, -2.67794504, 9.44945754, uturn);
  const Network n = net(road("262", 9.44945754, plan, lanes(lane(-1, width(3.2)))));
  const Route route = route_of(n);  // continuous, and not refused as a jump
  const Road& r = n.roads.front();
  for (const auto& st : route.stations()) {
    double best = 1e9;  // distance to the exact lane centre, sampled every 1 mm of road
    for (double s = 0.0; s <= r.length; s += 1e-3) {
      const ReferencePoint p = reference_at(r, s);
      const double t = lane_edges(r, r.sections.front(), -1, s).centre().v;
      best = std::min(best, std::hypot(st.centre.x - (p.x - t * std::sin(p.heading)),
                                       st.centre.y - (p.y + t * std::cos(p.heading))));
    }
    EXPECT_LT(best, 1e-3) << st.s;
  }
  const std::string inside = "<laneOffset s=\"0\" a=\"3.2\" b=\"0\" c=\"0\" d=\"0\"/>";
  const std::string what = expect_input_error(
      [&] { route_of(net(road("262", 9.44945754, plan, lanes(lane(-1, width(3.2)), "", inside)))); });
  EXPECT_NE(what.find("the lane's centre turns tighter than half its width (1.6 m)"), std::string::npos) << what;
}
