// Route geometry against analytic values.
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/scenario.hpp"

#include "route_invariants.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace calmride::scenarios;
using nlohmann::json;

namespace {
constexpr double kPi = 3.14159265358979323846;

json base_json() {
  return json{{"name", "t"},
              {"start", {{"x", 0.0}, {"y", 0.0}, {"heading_deg", 0.0}}},
              {"lane_width", 3.5},
              {"vehicle_width", 1.8},
              {"safety_margin", 0.2},
              {"station_spacing", 2.0},
              {"speed_limit_kmh", 50},
              {"initial_speed_kmh", 36},
              {"segments", json::array({json{{"type", "line"}, {"length", 100.0}},
                                        json{{"type", "arc"}, {"radius", 50.0}, {"angle_deg", 90.0}}})}};
}
}  // namespace

TEST(Route, LineThenLeftArcMatchesAnalyticGeometry) {
  const Route route(parse_scenario(base_json(), "test"));
  EXPECT_NEAR(route.length(), 100.0 + 50.0 * kPi / 2.0, 1e-9);
  const CentrePoint mid_line = route.at(40.0);
  EXPECT_NEAR(mid_line.x, 40.0, 1e-12);
  EXPECT_NEAR(mid_line.y, 0.0, 1e-12);
  EXPECT_EQ(mid_line.curvature, 0.0);
  // On the arc, the centre of the circle is (100, 50).
  const double theta = 0.3;  // rad travelled on the arc
  const CentrePoint on_arc = route.at(100.0 + 50.0 * theta);
  EXPECT_NEAR(on_arc.x, 100.0 + 50.0 * std::sin(theta), 1e-9);
  EXPECT_NEAR(on_arc.y, 50.0 - 50.0 * std::cos(theta), 1e-9);
  EXPECT_NEAR(on_arc.heading, theta, 1e-12);
  EXPECT_NEAR(on_arc.curvature, 1.0 / 50.0, 1e-15);
  const CentrePoint end = route.at(route.length());
  EXPECT_NEAR(end.x, 150.0, 1e-9);
  EXPECT_NEAR(end.y, 50.0, 1e-9);
  EXPECT_NEAR(end.heading, kPi / 2.0, 1e-12);
}

TEST(Route, RightArcHasNegativeCurvatureAndTurnsClockwise) {
  json j = base_json();
  j["segments"][1]["angle_deg"] = -90.0;
  const Route route(parse_scenario(j, "test"));
  const CentrePoint end = route.at(route.length());
  EXPECT_NEAR(end.x, 150.0, 1e-9);
  EXPECT_NEAR(end.y, -50.0, 1e-9);
  EXPECT_NEAR(end.heading, -kPi / 2.0, 1e-12);
  EXPECT_NEAR(route.at(120.0).curvature, -1.0 / 50.0, 1e-15);
}

TEST(Route, HeadingIsContinuousAcrossSegmentJoins) {
  const Route route(load_scenario("a12-exit"));
  for (double s = 0.5; s < route.length(); s += 0.5) {
    const double jump = std::remainder(route.at(s).heading - route.at(s - 0.5).heading, 2.0 * kPi);
    ASSERT_LE(std::abs(jump), 0.5 / 14.0 + 1e-9) << "at s = " << s;  // at most 0.5 m of the tightest arc
    const Eigen::Vector2d step = route.at(s).position() - route.at(s - 0.5).position();
    ASSERT_NEAR(step.norm(), 0.5, 1e-3) << "position jump at s = " << s;
  }
}

TEST(Route, StationsAreEvenlySpacedAndEndExactlyAtTheEnd) {
  const Route route(parse_scenario(base_json(), "test"));
  const auto& st = route.stations();
  const double expected_n = std::round(route.length() / 2.0);
  ASSERT_EQ(st.size(), static_cast<std::size_t>(expected_n) + 1);
  EXPECT_EQ(st.front().s, 0.0);
  EXPECT_EQ(st.back().s, route.length());
  for (std::size_t k = 1; k < st.size(); ++k) EXPECT_NEAR(st[k].s - st[k - 1].s, route.length() / expected_n, 1e-9);
}

TEST(Route, LateralAndSpeedBoundsComeFromLaneWidthVehicleAndLimits) {
  json j = base_json();
  j["segments"][1]["lane_width"] = 5.0;
  j["lane_taper_length"] = 0.0;  // sharp width change, checked below
  j["segments"][1]["speed_limit_kmh"] = 30.0;
  j["min_speed_kmh"] = 3.6;
  j["speed_limits"] = json::array({json{{"from", 10.0}, {"to", 20.0}, {"speed_limit_kmh", 40.0}}});
  const Route route(parse_scenario(j, "test"));
  for (const Station& st : route.stations()) {
    const bool on_arc = st.s > 100.0;
    const double half = (on_arc ? 5.0 : 3.5) / 2.0 - 0.9 - 0.2;
    EXPECT_NEAR(st.y_max, half, 1e-12) << st.s;
    EXPECT_NEAR(st.y_min, -half, 1e-12);
    const double v_max = on_arc ? 30.0 / 3.6 : (st.s >= 10.0 && st.s <= 20.0 ? 40.0 / 3.6 : 50.0 / 3.6);
    EXPECT_NEAR(st.v_max, v_max, 1e-12) << st.s;
    EXPECT_NEAR(st.v_min, 1.0, 1e-12);
  }
}

TEST(Route, LaneWidthTapersLinearlyAcrossAJoint) {
  json j = base_json();
  j["segments"][1]["lane_width"] = 5.0;
  j["lane_taper_length"] = 20.0;
  const Route route(parse_scenario(j, "test"));
  EXPECT_NEAR(route.lane_width_at(89.9), 3.5, 1e-12);
  EXPECT_NEAR(route.lane_width_at(95.0), 3.5 + 1.5 * 0.25, 1e-12);
  EXPECT_NEAR(route.lane_width_at(100.0), 4.25, 1e-12);
  EXPECT_NEAR(route.lane_width_at(105.0), 3.5 + 1.5 * 0.75, 1e-12);
  EXPECT_NEAR(route.lane_width_at(110.1), 5.0, 1e-12);
  const auto& st = route.stations();
  for (std::size_t k = 1; k < st.size(); ++k) EXPECT_LE(std::abs(st[k].y_max - st[k - 1].y_max), 1.5 / 10.0 + 1e-12);
}

TEST(Route, WaypointIsCentrePlusOffsetAlongLeftNormal) {
  const Route route(parse_scenario(base_json(), "test"));
  const std::size_t k = route.stations().size() - 1;  // end of the arc: heading +90 deg
  const Eigen::Vector2d w = route.waypoint(k, 0.5);
  EXPECT_NEAR(w.x(), 150.0 - 0.5, 1e-9);  // left of a north-bound car is west
  EXPECT_NEAR(w.y(), 50.0, 1e-9);
}

TEST(Route, TurnCountingFollowsTheDocumentedDefinition) {
  json j = base_json();
  j["segments"] = json::array({json{{"type", "line"}, {"length", 50.0}},
                               json{{"type", "arc"}, {"radius", 30.0}, {"angle_deg", 30.0}},
                               json{{"type", "arc"}, {"radius", 60.0}, {"angle_deg", 20.0}},   // same turn
                               json{{"type", "arc"}, {"radius", 40.0}, {"angle_deg", -45.0}},  // reversal: new turn
                               json{{"type", "line"}, {"length", 10.0}},
                               json{{"type", "arc"}, {"radius", 200.0}, {"angle_deg", 5.0}},  // < 10 deg: no turn
                               json{{"type", "line"}, {"length", 10.0}}});
  const RouteSummary s = Route(parse_scenario(j, "test")).summary();
  EXPECT_EQ(s.left_turns, 1);
  EXPECT_EQ(s.right_turns, 1);
  EXPECT_NEAR(s.turns[0].angle, 50.0 * kPi / 180.0, 1e-12);
  EXPECT_NEAR(s.min_radius, 30.0, 1e-12);
}

TEST(Route, A12ExitMatchesThePapersPublishedFacts) {
  const Route route(load_scenario("a12-exit"));
  const RouteSummary s = route.summary();
  EXPECT_NEAR(s.length, 920.0, 20.0);
  EXPECT_EQ(s.left_turns + s.right_turns, 11);
  EXPECT_EQ(s.left_turns, 4);
  EXPECT_EQ(s.right_turns, 7);
  EXPECT_EQ(s.roundabouts, 2);
  const Scenario& sc = route.scenario();
  EXPECT_NEAR(sc.initial_speed, 100.0 / 3.6, 1e-12);
  ASSERT_TRUE(sc.final_speed.has_value());
  EXPECT_NEAR(*sc.final_speed, 80.0 / 3.6, 1e-12);
  // ~200 m straights at both ends.
  EXPECT_EQ(sc.primitives.front().kind, Primitive::Kind::line);
  EXPECT_NEAR(sc.primitives.front().length, 200.0, 15.0);
  EXPECT_EQ(sc.primitives.back().kind, Primitive::Kind::line);
  EXPECT_NEAR(sc.primitives.back().length, 200.0, 15.0);
  // Between them a turn roughly every 50 m.
  const double middle = s.turns.back().s_end - s.turns.front().s_begin;
  EXPECT_NEAR(middle / 11.0, 50.0, 10.0);
}

TEST(Route, EveryBuiltinScenarioLoads) {
  const auto builtins = builtin_scenarios();
  ASSERT_GE(builtins.size(), 4u);
  for (const BuiltinInfo& info : builtins) {
    const Route route(load_scenario(info.name));
    calmride::test::expect_continuous(route, info.name);
    EXPECT_GT(route.stations().size(), 10u) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
  }
}

// An imported piece's own start pose must be where the route reaches it: a route
// that would jump (1 m sideways, or turned 0.1 rad) is refused naming the piece.
TEST(Route, ImportedPiecesThatDoNotMeetAreRefusedNamingThePiece) {
  Scenario sc = load_scenario("s-bend");
  sc.primitives.resize(2);
  for (Primitive& p : sc.primitives) p.kind = Primitive::Kind::line, p.curvature = p.curvature_end = 0.0;
  sc.primitives[0].start = Pose2{0.0, 0.0, 0.0};
  const double l = sc.primitives[0].length;
  sc.primitives[1].label = "road[id=9]/lane[id=-1] at s = 3";
  for (const Pose2& start : {Pose2{l, 1.0, 0.0}, Pose2{l, 0.0, 0.1}}) {
    sc.primitives[1].start = start;
    try {
      const Route route(sc);
      ADD_FAILURE() << "no InputError";
    } catch (const calmride::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("road[id=9]/lane[id=-1] at s = 3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("the route would jump here"), std::string::npos) << e.what();
    }
  }
  sc.primitives[1].start = Pose2{l + 0.005, 0.0, 0.002};  // within the join tolerances
  EXPECT_NO_THROW(Route{sc});
}

// A lane through points (a lane CSV): clothoids from point to point, each starting at
// its point, so the route meets every point. Points every 2 m on a circle of 50 m
// give the circle: stations on it within 1 mm and its curvature within 1e-4 1/m.
TEST(Route, ALaneThroughPointsOfACircleIsThatCircle) {
  LanePoints points;
  const double r = 50.0;
  for (int i = 0; i <= 100; ++i) {
    const double a = 2.0 * i / r;  // 2 m of arc per point
    points.x.push_back(r * std::sin(a)), points.y.push_back(r - r * std::cos(a)), points.rows.push_back(i + 2);
  }
  Scenario sc = points_scenario(points, "circle.csv");
  sc.initial_speed = sc.v_max;
  const Route route(sc);
  calmride::test::expect_continuous(route, "circle");
  EXPECT_NEAR(route.length(), 200.0, 1e-3);
  for (const Station& st : route.stations()) {
    EXPECT_NEAR(std::hypot(st.centre.x, st.centre.y - r), r, 1e-3) << st.s;
    if (st.s > 2.0 && st.s < route.length() - 2.0) {
      EXPECT_NEAR(st.centre.curvature, 1.0 / r, 1e-4) << st.s;
    }
  }
  // Too few distinct points, and a turn tighter than half the lane, name the source.
  LanePoints one;
  one.x = {0.0, 0.1}, one.y = {0.0, 0.0}, one.rows = {2, 3};
  EXPECT_THROW(points_scenario(one, "one.csv"), calmride::InputError);
  LanePoints hairpin;
  hairpin.x = {0.0, 1.0, 1.0, 0.0}, hairpin.y = {0.0, 0.0, 1.0, 1.0}, hairpin.rows = {2, 3, 4, 5};
  try {
    points_scenario(hairpin, "hairpin.csv");
    ADD_FAILURE() << "no InputError";
  } catch (const calmride::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hairpin.csv: row"), std::string::npos) << e.what();
  }
}
