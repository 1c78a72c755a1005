// CommonRoad scenarios: routes along real lanelet networks (US101, 2018b highway;
// Lanker, 2020a urban) against an independent reading of the lanelets' centre
// lines, the planning problem's start and goal, speed signs, obstacles, and
// errors naming file, element and value.
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "calmride/scenarios/route.hpp"
#include "route_invariants.hpp"
#include "centre_smoothing.hpp"
#include "scratch.hpp"

#include <gtest/gtest.h>
#include <pugixml.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

using namespace calmride;
using namespace calmride::scenarios;

namespace {

const std::string kData = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";
const std::string kUs101 = kData + "USA_US101-3_3_T-1.xml", kLanker = kData + "USA_Lanker-1_1_T-1.xml",
                  kA9 = kData + "DEU_A9-3_1_T-1.xml";
const std::string kExample = std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml";

using Points = std::vector<Eigen::Vector2d>;

// The reference: each lanelet's centre as the midpoints of its bound points, read
// with pugixml here (no code shared with the reader).
std::map<std::string, Points> reference_centres(const std::string& path) {
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_file(path.c_str()));
  std::map<std::string, Points> out;
  for (const pugi::xml_node l : doc.child("commonRoad").children("lanelet")) {
    Points left, right, centre;
    for (const pugi::xml_node p : l.child("leftBound").children("point"))
      left.emplace_back(p.child("x").text().as_double(), p.child("y").text().as_double());
    for (const pugi::xml_node p : l.child("rightBound").children("point"))
      right.emplace_back(p.child("x").text().as_double(), p.child("y").text().as_double());
    for (std::size_t i = 0; i < left.size(); ++i) centre.push_back(0.5 * (left[i] + right[i]));
    out[l.attribute("id").value()] = centre;
  }
  return out;
}

double distance_to(const Points& line, const Eigen::Vector2d& p) {
  double best = INFINITY;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d d = line[i + 1] - line[i];
    const double u = d.squaredNorm() > 0 ? std::clamp((p - line[i]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (line[i] + u * d - p).norm());
  }
  return best;
}

Route route_of(const std::string& path, const RoadSelection& selection) {
  Scenario s = commonroad::import_route(commonroad::read_document(path), selection);
  return Route(std::move(s));
}

RoadSelection lanelets(std::vector<std::string> ids) {
  RoadSelection s;
  s.lanelets = std::move(ids);
  return s;
}

// Every point of the route (0.25 m apart) within 5 cm of the chain's reference centre
// line, and every reference point within the route's span within 5 cm of the route.
void expect_on_centre_lines(const Route& route, const std::map<std::string, Points>& ref,
                            const std::vector<std::string>& chain, const std::string& what) {
  Points centre, drawn;
  for (const std::string& id : chain) centre.insert(centre.end(), ref.at(id).begin(), ref.at(id).end());
  double worst = 0.0;
  for (double s = 0.0; s <= route.length(); s += 0.25) {
    const CentrePoint c = route.at(s);
    drawn.push_back(c.position());
    worst = std::max(worst, distance_to(centre, c.position()));
  }
  EXPECT_LT(worst, 0.05) << what << ": the route strays from the lanelets' centre line";
  double worst_back = 0.0;  // over the centre points beside the route, not beyond its ends
  for (const Eigen::Vector2d& p : centre) {
    std::size_t nearest = 0;
    for (std::size_t k = 0; k < drawn.size(); ++k)
      if ((drawn[k] - p).norm() < (drawn[nearest] - p).norm()) nearest = k;
    if (nearest > 0 && nearest + 1 < drawn.size()) worst_back = std::max(worst_back, distance_to(drawn, p));
  }
  EXPECT_LT(worst_back, 0.05) << what << ": a centre point is missed";
  std::printf("%s: %.1f m, route within %.1f mm of the centre line, centre points within %.1f mm of the route\n",
              what.c_str(), route.length(), 1e3 * worst, 1e3 * worst_back);
  test::expect_continuous(route, what);
}

std::string error_of(const std::string& xml, const RoadSelection& selection = {}) {
  try {
    commonroad::import_route(commonroad::parse_document(xml, "bad.xml"), selection);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A two-lanelet 2020a file on the x axis; `edit` changes its text.
std::string small_file(const std::string& first_left =
                           "<point><x>0</x><y>1.75</y></point>"
                           "<point><x>50</x><y>1.75</y></point>") {
  return "<commonRoad commonRoadVersion=\"2020a\" timeStepSize=\"0.1\" benchmarkID=\"ZAM_Small-1_1_T-1\">"
         "<lanelet id=\"1\"><leftBound>" +
         first_left +
         "</leftBound><rightBound><point><x>0</x><y>-1.75</y></point><point><x>50</x><y>-1.75</y></point>"
         "</rightBound><successor ref=\"2\"/></lanelet>"
         "<lanelet id=\"2\"><leftBound><point><x>50</x><y>1.75</y></point><point><x>100</x><y>1.75</y></point>"
         "</leftBound><rightBound><point><x>50</x><y>-1.75</y></point><point><x>100</x><y>-1.75</y></point>"
         "</rightBound><predecessor ref=\"1\"/></lanelet>"
         "<planningProblem id=\"7\"><initialState><position><point><x>%X</x><y>0.5</y></point></position>"
         "<orientation><exact>0</exact></orientation><time><exact>0</exact></time><velocity><exact>10</exact>"
         "</velocity></initialState><goalState><position><lanelet ref=\"2\"/></position></goalState>"
         "</planningProblem></commonRoad>";
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

}  // namespace

TEST(CommonRoad, RealHighwayAndUrbanRoutesFollowTheLaneletCentreLines) {
  const auto us101 = reference_centres(kUs101), lanker = reference_centres(kLanker), a9 = reference_centres(kA9);
  expect_on_centre_lines(route_of(kUs101, lanelets({"31", "29"})), us101, {"31", "29"}, "US101 31,29 (2018b)");
  for (const std::vector<std::string>& chain :
       {std::vector<std::string>{"436", "446", "456"}, std::vector<std::string>{"438", "448", "458"},
        std::vector<std::string>{"436", "444", "454"}}) {
    const Route route = route_of(kA9, lanelets(chain));
    expect_on_centre_lines(route, a9, chain, "A9 from " + chain.front() + " (2018b)");
    EXPECT_NEAR(route.v_max_at(100.0), 27.78, 1e-12);  // <speedLimit> (2018b), m/s
  }
  for (const std::vector<std::string>& chain :
       {std::vector<std::string>{"3419", "3432", "3440", "3667", "3666", "3489"},
        std::vector<std::string>{"3422", "3433", "3442", "3665", "3664", "3492"}})
    expect_on_centre_lines(route_of(kLanker, lanelets(chain)), lanker, chain,
                           "Lanker from " + chain.front() + " (2020a)");
}

TEST(CommonRoad, ThePlanningProblemStartsTheRouteAndNamesItsGoal) {
  const Route route = route_of(kUs101, {});  // the first (only) problem, 396
  const Scenario& s = route.scenario();
  const CentrePoint start = route.at(0.0);
  // The initial state (0, 0) lies on lanelet 31: the route starts beside it, the offset is its distance.
  const Eigen::Vector2d to_start = Eigen::Vector2d(0.0, 0.0) - start.position();
  EXPECT_NEAR(to_start.dot(start.left_normal()), s.initial_offset, 1e-3);
  EXPECT_LT(std::abs(to_start.dot(Eigen::Vector2d(std::cos(start.heading), std::sin(start.heading)))), 5e-3);
  EXPECT_LT(std::abs(s.initial_offset), 0.5);
  EXPECT_NEAR(std::remainder(start.heading - -0.72, 2 * M_PI), 0.0, 0.05);
  EXPECT_DOUBLE_EQ(s.initial_speed, 9.65);
  // The goal is lanelet 31 itself: the route ends where 31 does.
  const Points c31 = reference_centres(kUs101).at("31");
  EXPECT_LT((route.at(route.length()).position() - c31.back()).norm(), 0.05);
  expect_on_centre_lines(route, reference_centres(kUs101), {"31"}, "US101 problem 396");
  RoadSelection named;
  named.planning_problem = "396";
  EXPECT_EQ(route_of(kUs101, named).length(), route.length());
  named.planning_problem = "9";
  EXPECT_THROW(route_of(kUs101, named), InputError);
}

TEST(CommonRoad, AGoalAreaIsReachedThroughSuccessorsAndSignsLimitTheSpeed) {
  const Route route = route_of(kExample, {});
  const Scenario& s = route.scenario();
  EXPECT_NE(s.description.find("lanelets 100, 101, 102"), std::string::npos) << s.description;
  EXPECT_NEAR(s.initial_offset, -0.3, 1e-6);
  EXPECT_DOUBLE_EQ(s.initial_speed, 12.0);
  EXPECT_NEAR(route.length(), 170.0, 0.1);              // from x = 10 along 50 + 40 + 80 m
  EXPECT_NEAR(route.v_max_at(20.0), 50.0 / 3.6, 1e-9);  // lanelet 100: no sign, the urban default
  EXPECT_NEAR(route.v_max_at(100.0), 11.1111, 1e-9);    // lanelets 101, 102: sign 300, 274 at 11.1111 m/s
  // The sign's limit starts where lanelet 101 does (x = 60, s = 50 from the start at x = 10; within the
  // centre line's 3 cm), not at its second centre point.
  EXPECT_NEAR(route.v_max_at(49.95), 50.0 / 3.6, 1e-9);
  EXPECT_NEAR(route.v_max_at(50.05), 11.1111, 1e-9);
  ASSERT_EQ(s.lanes_drawn.size(), 4u);
  int on_route = 0;
  for (const LaneStrip& l : s.lanes_drawn) on_route += l.on_route;
  EXPECT_EQ(on_route, 3);
  EXPECT_EQ(*s.time_step, 0.1);
  ASSERT_EQ(s.boxes_drawn.size(), 2u);
  EXPECT_EQ(s.boxes_drawn[0].states.size(), 1u);   // static obstacle 500
  EXPECT_EQ(s.boxes_drawn[1].states.size(), 51u);  // dynamic obstacle 501: initial state and 50 more
  EXPECT_NEAR(s.boxes_drawn[1].states.back().t, 5.0, 1e-12);
  EXPECT_NEAR(s.boxes_drawn[1].states.back().x, 55.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.boxes_drawn[1].length, 4.6);
  expect_on_centre_lines(route, reference_centres(kExample), {"100", "101", "102"}, "example problem 1");
}

// DEU_A9-3_1_T-1's planning problem starts 0.92 m right of its lanelet's centre, inside
// the lane but outside the car's corridor (+-0.617 m): the bound opens to the start and
// closes by smoothstep over 3 s at its speed; a start off every lanelet is refused with
// its distance.
TEST(CommonRoad, AnOffCentreStartOpensTheBoundsAndTheyClose) {
  const Route route = route_of(kA9, {});
  const Scenario& s = route.scenario();
  EXPECT_NEAR(s.initial_offset, -0.9157, 1e-3);
  const double own = route.y_max_at(0.0), opening = s.start_opening;
  EXPECT_NEAR(own, 0.6165, 1e-3);
  EXPECT_NEAR(opening, 3.0 * 28.2656, 1e-9);
  EXPECT_NEAR(route.y_min_at(0.0), s.initial_offset, 1e-12);  // the start on the bound
  EXPECT_NEAR(route.y_min_at(opening / 2), -std::max(route.y_max_at(opening / 2), 0.9157 * 0.5), 1e-3);
  EXPECT_NEAR(route.y_min_at(opening), -route.y_max_at(opening), 1e-12);  // closed
  EXPECT_NEAR(route.y_max_at(0.0), own, 1e-12);                           // the other side keeps its own
  EXPECT_NEAR(route.stations().front().y_min, s.initial_offset, 1e-12);
  std::string xml;
  {
    std::ifstream in(kA9);
    xml.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string x = "<x>331.22634</x>";
  ASSERT_NE(xml.find(x), std::string::npos);
  xml.replace(xml.find(x), x.size(), "<x>-400</x>");
  try {
    commonroad::import_route(commonroad::parse_document(xml, "a9.xml"), {});
    ADD_FAILURE() << "a start off the lanelets was routed";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("planningProblem[id=1]/initialState/position"), std::string::npos) << what;
    EXPECT_NE(what.find("the nearest lanelet is 98."), std::string::npos) << what;
  }
}

// An initial speed beyond the start's bounds (above its limit, or below the 1 m/s floor)
// is planned from the bound, and the description says so; the route is not refused.
TEST(CommonRoad, AnInitialSpeedBeyondTheBoundsStartsAtTheBound) {
  for (const auto& [speed, from] : {std::pair<std::string, double>{"30", 13.8889}, {"0", 1.0}}) {
    std::string xml =
        with(with(small_file(), "%X", "10"), "<velocity><exact>10</exact>", "<velocity><exact>" + speed + "</exact>");
    xml = with(xml, "</rightBound><successor", "</rightBound><speedLimit>13.8889</speedLimit><successor");
    const Scenario s = commonroad::import_route(commonroad::parse_document(xml, "small.xml"), {});
    EXPECT_DOUBLE_EQ(s.initial_speed, from);
    EXPECT_NE(s.description.find("its initial speed " + speed + " m/s planned from"), std::string::npos)
        << s.description;
    EXPECT_NO_THROW(Route{s});
  }
}

TEST(CommonRoad, ANamedChainMustLinkThroughSuccessors) {
  EXPECT_NE(error_of(with(small_file(), "%X", "10"), lanelets({"2", "1"}))
                .find("--lanelet = 1: is not a successor "
                      "of lanelet 2 (its successors: none)"),
            std::string::npos);
  EXPECT_NE(error_of(with(small_file(), "%X", "10"), lanelets({"1", "9"})).find("--lanelet = 9: names no lanelet"),
            std::string::npos);
  const Route both = Route(commonroad::import_route(
      commonroad::parse_document(with(small_file(), "%X", "10"), "small.xml"), lanelets({"1", "2"})));
  EXPECT_NEAR(both.length(), 100.0, 1e-6);
  EXPECT_NEAR(both.scenario().initial_speed, 50.0 / 3.6, 1e-12);  // no problem named: the speed limit
}

TEST(CommonRoad, BadFilesAreRefusedNamingFileElementAndValue) {
  const std::string good = with(small_file(), "%X", "10");
  const auto expect_error = [](const std::string& what, const std::string& part) {
    EXPECT_NE(what.find(part), std::string::npos) << "\n  got: " << what << "\n  expected: " << part;
    EXPECT_EQ(what.rfind("bad.xml", 0), 0u) << what;
  };
  expect_error(error_of(with(small_file(""), "%X", "10")), "lanelet[id=1]/leftBound = 0 points: needs two at least");
  expect_error(error_of(with(with(good, "<leftBound>", "<left>"), "</leftBound>", "</left>")),
               "lanelet[id=1]/leftBound: is missing");
  expect_error(error_of(with(small_file("<point><x>0</x><y>1.75</y></point><point><x>25</x><y>1.75</y></point>"
                                        "<point><x>50</x><y>1.75</y></point>"),
                             "%X", "10")),
               "lanelet[id=1] = 3 left and 2 right points: the bounds must have as many points");
  expect_error(
      error_of(with(good, "<x>50</x><y>1.75</y></point></leftBound>", "<x>5e</x><y>1.75</y></point></leftBound>")),
      "lanelet[id=1]/leftBound/point[1]/x = \"5e\": is not a finite decimal number");
  expect_error(error_of(with(good, "successor ref=\"2\"", "successor ref=\"8\"")),
               "lanelet[id=1]/successor = 8: names no lanelet of the file");
  expect_error(error_of(with(small_file(), "%X", "500")),
               "planningProblem[id=7]/initialState/position = (500, 0.5): lies on no lanelet");
  expect_error(error_of(with(good, "2020a", "2017a")), "commonRoad@commonRoadVersion = \"2017a\": calmride reads");
  expect_error(error_of(with(good, "<orientation><exact>0</exact>", "<orientation><exact>3.1</exact>")),
               "lies on no lanelet driven in its orientation (3.1 rad; the lanelets under it run the other way)");
  expect_error(error_of(with(good, "<lanelet id=\"2\">", "<lanelet id=\"1\">")), "a second lanelet has this id");
  expect_error(error_of(good,
                        [] {
                          RoadSelection r;
                          r.roads = {"1"};
                          return r;
                        }()),
               "--road/--lane");
  // A successor that does not start where its predecessor ends.
  expect_error(error_of(with(good, "<point><x>50</x><y>1.75</y></point><point><x>100</x>",
                             "<point><x>52</x><y>1.75</y></point><point><x>100</x>"),
                        lanelets({"1", "2"})),
               "lanelet[id=2] = gap 1 m: does not start where lanelet 1 ends");
}

TEST(CommonRoad, TheListingNamesLaneletsAndProblems) {
  const std::string text = commonroad::describe(commonroad::read_document(kExample));
  for (const char* part : {"(CommonRoad 2020a)", "lanelets      4, planning problems 1, obstacles 2",
                           "101         40.0      102                   urban         40.0 km/h",
                           "planning problem 1: start (10.00, -0.30) m", "goal area at (154.21, 31.26), steps 100-200"})
    EXPECT_NE(text.find(part), std::string::npos) << part << "\n" << text;
}

namespace {
std::vector<internal::CentreVertex> vertices(const Points& at) {
  std::vector<internal::CentreVertex> v;
  for (const Eigen::Vector2d& p : at) v.push_back({p, 3.5, std::nullopt, "p", std::nullopt});
  return v;
}
double curvature_of(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, w = c - b;
  return 2.0 * (u.x() * w.y() - u.y() * w.x()) / (u.norm() * w.norm() * (c - a).norm());
}
}  // namespace

// The smoothing on shapes with known answers: a straight line stays; chords of a
// circle stay round (curvature 1/R within 10 %: no rate to remove); a kink of 0.3 rad
// is spread over metres within the band, never leaving it.
TEST(CentreSmoothing, KeepsLinesAndCirclesAndSpreadsAKinkWithinTheBand) {
  const internal::Smoothing smoothing{1.0, 0.03};
  for (const internal::CentreVertex& v :
       internal::smoothest_within(vertices({{0, 0}, {10, 0}, {30, 0}}), smoothing).points)
    EXPECT_NEAR(v.at.y(), 0.0, 1e-9);
  Points circle;
  const double radius = 50.0;
  for (int k = 0; k <= 50; ++k)  // 2 m chords: their middles 1 cm inside the circle, within the band
    circle.emplace_back(radius * std::sin(0.04 * k), radius * (1.0 - std::cos(0.04 * k)));
  const auto round = internal::smoothest_within(vertices(circle), smoothing).points;
  for (std::size_t j = 5; j + 5 < round.size(); ++j) {
    // the squared-curvature term flattens it against the band's inner edge, the rate term keeps it round
    EXPECT_LT(std::abs((round[j].at - Eigen::Vector2d(0, radius)).norm() - radius), 0.031);
    EXPECT_NEAR(curvature_of(round[j - 1].at, round[j].at, round[j + 1].at), 1.0 / radius, 0.1 / radius) << j;
  }
  const Points kink{{0, 0}, {20, 0}, {20 + 20 * std::cos(0.3), 20 * std::sin(0.3)}};
  const internal::Smoothed kinked = internal::smoothest_within(vertices(kink), smoothing);
  EXPECT_EQ(kinked.status, core::MethodStatus::converged);
  EXPECT_GT(kinked.rounds, 1);  // the kink holds points on the band
  const auto& spread = kinked.points;
  double peak = 0.0, turning_over = 0.0;
  for (std::size_t j = 0; j < spread.size(); ++j) {
    EXPECT_LE(distance_to(kink, spread[j].at), 0.03 + 1e-9);
    if (j > 0 && j + 1 < spread.size()) {
      const double k = curvature_of(spread[j - 1].at, spread[j].at, spread[j + 1].at);
      peak = std::max(peak, k);
      if (k > 0.01) turning_over += 0.5 * (spread[j + 1].at - spread[j - 1].at).norm();
    }
  }
  // The arc 3 cm inside the corner has curvature 0.38 1/m (R (1 / cos 0.15 - 1) = 3 cm); the
  // smoothest line, using the band on both sides of the chords, stays well below it.
  EXPECT_LT(peak, 0.6 * 0.38);
  EXPECT_GT(turning_over, 2.0);  // m over which it turns
  std::printf("kink of 0.3 rad: peak curvature %.3f 1/m, turning over %.1f m\n", peak, turning_over);
}
