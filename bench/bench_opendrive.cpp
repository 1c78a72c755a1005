// OpenDRIVE import and the road surface under the car, measured.
//  1. A synthetic network of N roads of 50 m (lines, arcs, clothoids,
//     paramPoly3; 2 + 2 lanes with shoulders, laneOffset, width polynomials,
//     grades and banking; every 10th link through a junction), chained into
//     one route: parse + convert (import, Route) time, best of 5.
//  2. The closed loop (Stanley, raycast, 1 kHz physics) on the first 2 km of
//     that network, flat (the flat-road shortcut) and with its elevation and
//     banking (RoadSurface on every wheel ray): real-time factor, best of 3.
//  3. One 100 m road whose section has 1 000, 2 000 and 4 000 right lanes:
//     load + convert time, best of 3 (the import was cubic in the lanes).
//  4. 10 000, 50 000 and 130 000 separate roads: parse time (it was quadratic in
//     the roads), and one road of 5 000 to 50 000 geometries and as many lane
//     sections: load + convert (it was their product).
// Usage: bench_opendrive [ROADS=1000]
#include "calmride/planner/integral.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/surface.hpp"
#include "calmride/tracking/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

using namespace calmride;
namespace od = calmride::scenarios::opendrive;

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

std::string lanes() {
  const std::string w = "<width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/>";
  // 3.4 m at both ends of every road (linked lanes meet), 3.6 m at mid-road.
  const std::string grow = "<width sOffset=\"0\" a=\"3.4\" b=\"0\" c=\"0.00012\" d=\"-0.0000024\"/>";
  return "<lanes><laneOffset s=\"0\" a=\"0.1\" b=\"0\" c=\"0\" d=\"0\"/><laneSection s=\"0\"><left>"
         "<lane id=\"2\" type=\"shoulder\">" +
         w + "</lane><lane id=\"1\" type=\"driving\">" + w +
         "</lane></left>"
         "<center><lane id=\"0\" type=\"none\"/></center><right>"
         "<lane id=\"-1\" type=\"driving\"><link><predecessor id=\"-1\"/><successor id=\"-1\"/></link>" +
         grow +
         "<speed sOffset=\"0\" max=\"80\" unit=\"km/h\"/></lane>"
         "<lane id=\"-2\" type=\"driving\">" +
         w + "</lane><lane id=\"-3\" type=\"shoulder\">" + w + "</lane></right></laneSection></lanes>";
}

// Road i of the chain, starting at pose (x, y, h) and height z; its shape cycles through the geometry kinds.
std::string road(int i, int count, double x, double y, double h, double z, bool surface) {
  const double length = 50.0, k = (i % 2 ? 1.0 : -1.0) / 400.0;
  std::string shape;
  switch (i % 4) {
    case 0:
      shape = "<line/>";
      break;
    case 1:
      shape = "<arc curvature=\"" + num(k) + "\"/>";
      break;
    case 2:
      shape = "<spiral curvStart=\"0\" curvEnd=\"" + num(k) + "\"/>";
      break;
    default:
      shape =
          "<paramPoly3 aU=\"0\" bU=\"50\" cU=\"0\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"1.5\" dV=\"-0.8\" "
          "pRange=\"normalized\"/>";
  }
  // paramPoly3's length is its arc length; the others are 50 m.
  const double len = i % 4 == 3 ? 50.0238 : length;
  const std::string id = std::to_string(i), next = std::to_string(i + 1), prev = std::to_string(i - 1);
  const bool junction_after = i % 10 == 9 && i + 1 < count;
  std::string links;
  if (i > 0)
    links += (i % 10 == 0) ? "<predecessor elementType=\"junction\" elementId=\"j" + prev + "\"/>"
                           : "<predecessor elementType=\"road\" elementId=\"" + prev + "\" contactPoint=\"end\"/>";
  if (i + 1 < count)
    links += junction_after ? "<successor elementType=\"junction\" elementId=\"j" + id + "\"/>"
                            : "<successor elementType=\"road\" elementId=\"" + next + "\" contactPoint=\"start\"/>";
  std::string profile;
  if (surface) {
    const double grade = i % 2 ? 0.02 : -0.02;
    profile = "<elevationProfile><elevation s=\"0\" a=\"" + num(z) + "\" b=\"" + num(grade) +
              "\" c=\"0\" d=\"0\"/></elevationProfile>"
              "<lateralProfile><superelevation s=\"0\" a=\"" +
              num(i % 4 == 1 ? -20.0 * k : 0.0) + "\" b=\"0\" c=\"0\" d=\"0\"/></lateralProfile>";
  }
  return "<road id=\"" + id + "\" length=\"" + num(len) + "\" junction=\"-1\"><link>" + links +
         "</link>"
         "<type s=\"0\" type=\"rural\"><speed max=\"50\" unit=\"mph\"/></type>" +
         profile + "<planView><geometry s=\"0\" x=\"" + num(x) + "\" y=\"" + num(y) + "\" hdg=\"" + num(h) +
         "\" length=\"" + num(len) + "\">" + shape + "</geometry></planView>" + lanes() + "</road>";
}

// The network's XML: roads placed end to end (each end from calmride's own evaluation of the road alone).
std::string network(int count, bool surface) {
  std::string roads, junctions;
  double x = 0, y = 0, h = 0, z = 0;
  for (int i = 0; i < count; ++i) {
    const std::string r = road(i, count, x, y, h, z, surface);
    roads += r;
    const od::Network one = od::parse_network("<OpenDRIVE>" + r + "</OpenDRIVE>", "road");
    const od::ReferencePoint end = od::reference_at(one.roads.front(), one.roads.front().length);
    x = end.x, y = end.y, h = end.heading, z += (i % 2 ? 0.02 : -0.02) * one.roads.front().length;
    if (i % 10 == 9 && i + 1 < count)
      junctions += "<junction id=\"j" + std::to_string(i) + "\"><connection id=\"0\" incomingRoad=\"" +
                   std::to_string(i) + "\" connectingRoad=\"" + std::to_string(i + 1) +
                   "\" contactPoint=\"start\"><laneLink from=\"-1\" to=\"-1\"/></connection></junction>";
  }
  return "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>" + roads + junctions +
         "</OpenDRIVE>";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

scenarios::Route route_from(const std::string& xml) {
  scenarios::Scenario s;
  s.source = "synthetic.xodr";
  s.name = "synthetic";
  od::import_route(od::parse_network(xml, s.source), {}, s);
  s.initial_speed = 13.0;  // m/s: within the 50 km/h the import gives the route at its start
  return scenarios::Route(std::move(s));
}

// One straight 100 m road whose only section has `count` right lanes of 3.5 m.
std::string wide_road(int count) {
  std::string right;
  for (int i = 1; i <= count; ++i)
    right += "<lane id=\"-" + std::to_string(i) +
             "\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane>";
  return "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/><road id=\"1\" length=\"100\" "
         "junction=\"-1\">"
         "<planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "
         "length=\"100\"><line/></geometry></planView><lanes><laneSection s=\"0\">"
         "<center><lane id=\"0\" type=\"none\"/></center><right>" +
         right + "</right></laneSection></lanes></road></OpenDRIVE>";
}

void wide_sections() {
  std::printf("\n| one 100 m road, right lanes | XML (KB) | load + convert (s), best of 3 |\n|---|---|---|\n");
  for (const int lanes : {1000, 2000, 4000}) {
    const std::string xml = wide_road(lanes);
    double best = 1e9;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const scenarios::Route route = route_from(xml);
      best = std::min(best, seconds_since(t0));
      if (route.scenario().lanes_drawn.size() != static_cast<std::size_t>(lanes))
        std::printf("(drew %zu lanes)\n", route.scenario().lanes_drawn.size());
    }
    std::printf("| %d | %.0f | %.3f |\n", lanes, static_cast<double>(xml.size()) / 1e3, best);
  }
}

// `count` separate straight 10 m roads, each with one lane section and a speed record
// (the size of a 50 MB file at 130 000 roads): parse time must be linear in them.
std::string many_roads(int count) {
  std::string xml = "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>";
  for (int i = 0; i < count; ++i)
    xml += "<road id=\"" + std::to_string(i) + "\" name=\"road " + std::to_string(i) +
           "\" length=\"10\" junction=\"-1\"><type s=\"0\" type=\"town\"><speed max=\"50\" unit=\"km/h\"/>"
           "</type><planView><geometry s=\"0\" x=\"" +
           num(20.0 * (i % 1000)) + "\" y=\"" + num(20.0 * (i / 1000)) +
           "\" hdg=\"0\" length=\"10\"><line/></geometry></planView><lanes><laneSection s=\"0\"><center><lane "
           "id=\"0\" type=\"none\"/></center><right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" "
           "a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane><lane id=\"-2\" type=\"shoulder\"><width "
           "sOffset=\"0\" a=\"1\" b=\"0\" c=\"0\" d=\"0\"/></lane></right></laneSection></lanes></road>";
  return xml + "</OpenDRIVE>";
}

// One straight road of `count` line geometries and `count` lane sections, 1 m each.
std::string long_road(int count) {
  std::string geometries, sections;
  for (int i = 0; i < count; ++i) {
    geometries += "<geometry s=\"" + std::to_string(i) + "\" x=\"" + std::to_string(i) +
                  "\" y=\"0\" hdg=\"0\" length=\"1\"><line/></geometry>";
    sections += "<laneSection s=\"" + std::to_string(i) +
                "\"><center><lane id=\"0\" type=\"none\"/></center><right><lane id=\"-1\" "
                "type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane></right>"
                "</laneSection>";
  }
  return "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/><road id=\"1\" length=\"" +
         std::to_string(count) + "\" junction=\"-1\"><planView>" + geometries + "</planView><lanes>" + sections +
         "</lanes></road></OpenDRIVE>";
}

void scaling() {
  std::printf("\n| separate 10 m roads | XML (MB) | parse (s), best of 3 | per road (us) |\n|---|---|---|---|\n");
  for (const int count : {10000, 50000, 130000}) {
    const std::string xml = many_roads(count);
    double best = 1e9;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const od::Network net = od::parse_network(xml, "many.xodr");
      best = std::min(best, seconds_since(t0));
      if (net.roads.size() != static_cast<std::size_t>(count)) std::printf("(read %zu roads)\n", net.roads.size());
    }
    std::printf("| %d | %.1f | %.3f | %.2f |\n", count, static_cast<double>(xml.size()) / 1e6, best,
                1e6 * best / count);
  }
  std::printf("\n| one road: geometries = lane sections | XML (MB) | load + convert (s), best of 3 |\n|---|---|---|\n");
  for (const int count : {5000, 20000, 50000}) {
    const std::string xml = long_road(count);
    double best = 1e9;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const scenarios::Route route = route_from(xml);
      best = std::min(best, seconds_since(t0));
    }
    std::printf("| %d | %.1f | %.3f |\n", count, static_cast<double>(xml.size()) / 1e6, best);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 1000;
  const std::string xml = network(count, true);
  double best_parse = 1e9, best_total = 1e9;
  std::size_t pieces = 0;
  double length = 0.0;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const od::Network net = od::parse_network(xml, "synthetic.xodr");
    best_parse = std::min(best_parse, seconds_since(t0));
    scenarios::Scenario s;
    s.source = net.source, s.name = "synthetic";
    od::import_route(net, {}, s);
    s.initial_speed = 13.0;  // m/s: within the 50 km/h the import gives the route at its start
    const scenarios::Route route(std::move(s));
    best_total = std::min(best_total, seconds_since(t0));
    pieces = route.scenario().primitives.size(), length = route.length();
  }
  std::printf("network: %d roads, %.1f km of XML (%.1f MB); route %.1f km, %zu clothoid pieces, %zu stations\n", count,
              count * 0.05, static_cast<double>(xml.size()) / 1e6, length / 1000.0, pieces,
              static_cast<std::size_t>(length / 2.0) + 1);
  std::printf("load + convert: %.3f s (parse %.3f s, import + Route %.3f s), best of 5; goal <= 1 s\n\n", best_total,
              best_parse, best_total - best_parse);

  std::printf("| road (first 40 roads, 2 km) | x real time (raycast, stanley, 15 m/s) |\n|---|---|\n");
  for (const bool surface : {false, true}) {
    const scenarios::Route route = route_from(network(40, surface));
    std::vector<double> s, offsets, speeds;
    for (const scenarios::Station& st : route.stations())
      s.push_back(st.s), offsets.push_back(0.0), speeds.push_back(15.0);
    const planner::Plan plan =
        planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                               planner::initial_previous_point(route, planner::KinematicsModel::paper));
    tracking::SimOptions options;
    if (!route.flat()) options.surface = std::make_shared<const scenarios::RoadSurface>(route);
    double best = 1e9, sim_time = 0.0;
    for (int rep = 0; rep < 3; ++rep) {
      const tracking::SimLog log = tracking::simulate(plan, vehicle::VehicleParams{}, vehicle::Model::raycast,
                                                      tracking::Controller::stanley, tracking::Gains{}, options);
      best = std::min(best, log.wall_time_s);
      sim_time = log.stop_time;
      if (!log.completed()) std::printf("(run stopped: %s)\n", log.stop_text().c_str());
    }
    std::printf("| %s | %.0f |\n", surface ? "with elevation and banking (RoadSurface per ray)" : "flat",
                sim_time / best);
  }
  wide_sections();
  scaling();
  return 0;
}
