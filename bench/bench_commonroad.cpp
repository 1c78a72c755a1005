// CommonRoad import, measured: a synthetic 2020a network of LANES parallel lanes
// of CHAIN lanelets each (50 m, 21 points a bound, every lane bending gently,
// adjacent links, a max-speed sign, one planning problem and 20 dynamic obstacles
// of 100 states): parse alone, and parse + route (the planning problem's chain
// through successors to the goal, corners rounded, the Route built), best of 5.
// Usage: bench_commonroad [LANES=20 CHAIN=20]   (400 lanelets by default)
#include "best_of.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "calmride/scenarios/route.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace calmride;
using calmride::bench::best_of;
namespace cr = calmride::scenarios::commonroad;

namespace {

std::string point(double x, double y) {
  return "<point><x>" + core::format_number(x) + "</x><y>" + core::format_number(y) + "</y></point>";
}

// The lane centre of lane j at distance s: a gentle wave, 3.5 m apart.
double centre_y(int lane, double s) { return 3.5 * lane + 2.0 * std::sin(s / 80.0); }

std::string network(int lanes, int chain) {
  std::string xml = "<commonRoad commonRoadVersion=\"2020a\" timeStepSize=\"0.1\" benchmarkID=\"ZAM_Bench-1_1_T-1\">";
  for (int j = 0; j < lanes; ++j)
    for (int i = 0; i < chain; ++i) {
      const std::string id = std::to_string(1000 * (j + 1) + i);
      std::string left = "<leftBound>", right = "<rightBound>";
      for (int k = 0; k <= 20; ++k) {
        const double s = 50.0 * i + 2.5 * k;
        left += point(s, centre_y(j, s) + 1.75), right += point(s, centre_y(j, s) - 1.75);
      }
      xml += "<lanelet id=\"" + id + "\">" + left + "</leftBound>" + right + "</rightBound>";
      if (i > 0) xml += "<predecessor ref=\"" + std::to_string(1000 * (j + 1) + i - 1) + "\"/>";
      if (i + 1 < chain) xml += "<successor ref=\"" + std::to_string(1000 * (j + 1) + i + 1) + "\"/>";
      if (j > 0) xml += "<adjacentRight ref=\"" + std::to_string(1000 * j + i) + "\" drivingDir=\"same\"/>";
      xml += "<laneletType>urban</laneletType><trafficSignRef ref=\"1\"/></lanelet>";
    }
  xml +=
      "<trafficSign id=\"1\"><trafficSignElement><trafficSignID>274</trafficSignID><additionalValue>13.8889"
      "</additionalValue></trafficSignElement></trafficSign>";
  for (int o = 0; o < 20; ++o) {
    xml += "<dynamicObstacle id=\"" + std::to_string(90000 + o) +
           "\"><type>car</type><shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>";
    for (int k = 0; k <= 100; ++k) {
      const std::string tag = k == 0 ? "initialState" : "state";
      if (k == 1) xml += "<trajectory>";
      const double s = 10.0 * o + k;
      xml += "<" + tag + "><position>" + point(s, centre_y(o % lanes, s)) + "</position><orientation><exact>0" +
             "</exact></orientation><time><exact>" + std::to_string(k) + "</exact></time></" + tag + ">";
    }
    xml += "</trajectory></dynamicObstacle>";
  }
  xml += "<planningProblem id=\"1\"><initialState><position>" + point(5.0, centre_y(0, 5.0)) +
         "</position><orientation><exact>0.02</exact></orientation><time><exact>0</exact></time><velocity><exact>10"
         "</exact></velocity></initialState><goalState><position><lanelet ref=\"" +
         std::to_string(1000 + chain - 1) + "\"/></position></goalState></planningProblem></commonRoad>";
  return xml;
}

}  // namespace

int main(int argc, char** argv) {
  const int lanes = argc > 1 ? std::atoi(argv[1]) : 20, chain = argc > 2 ? std::atoi(argv[2]) : 20;
  const std::string xml = network(lanes, chain);
  double length = 0.0;
  std::size_t pieces = 0;
  const double parse = best_of(5, [&] { (void)cr::parse_document(xml, "bench.xml"); });
  const double total = best_of(5, [&] {
    const scenarios::Route route(cr::import_route(cr::parse_document(xml, "bench.xml"), {}));
    length = route.length(), pieces = route.scenario().primitives.size();
  });
  std::printf("CommonRoad: %d lanelets (%d lanes x %d), %.1f MB of XML\n", lanes * chain, lanes, chain,
              static_cast<double>(xml.size()) / 1e6);
  std::printf("  parse                 %.4f s\n", parse);
  std::printf("  parse + route         %.4f s  (route %.0f m, %zu clothoid pieces; goal: <= 0.2 s for 400 lanelets)\n",
              total, length, pieces);
  // One straight two-point lanelet of 10 and 100 km (the import was quadratic in the length).
  for (const double km : {10.0, 100.0}) {
    const std::string m = core::format_number(1000.0 * km);
    const std::string one =
        "<commonRoad commonRoadVersion=\"2020a\" timeStepSize=\"0.1\"><lanelet id=\"1\"><leftBound>" + point(0, 1.75) +
        point(1000.0 * km, 1.75) + "</leftBound><rightBound>" + point(0, -1.75) + point(1000.0 * km, -1.75) +
        "</rightBound></lanelet></commonRoad>";
    scenarios::RoadSelection lanelet;
    lanelet.lanelets = {"1"};
    const double t =
        best_of(3, [&] { (void)scenarios::Route(cr::import_route(cr::parse_document(one, "long.xml"), lanelet)); });
    std::printf("  one %3.0f km lanelet   %.3f s  (goal: 100 km <= 2 s, linear)\n", km, t);
  }
  return 0;
}
