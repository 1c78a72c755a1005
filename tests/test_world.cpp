// The world checks on worlds built here: shapes against analytic distances and
// contact times; road users against a separating-axis test written here (no code
// shared with the checker); the road (union of lanes, lane changes, direction); goal
// and start conditions; bad obstacles in CommonRoad files.
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "calmride/scenarios/world_check.hpp"
#include "sat_reference.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

using namespace calmride;
using namespace calmride::scenarios;

namespace {

using test::corners;
using test::Corners;
using test::sat_overlap;

// A straight two-lane road along +x from 0 to 200 m: lane "right" (y in [-3.5, 0]) and
// lane "left" (y in [0, 3.5]), both driven towards +x, or "left" towards -x.
World two_lane_road(bool left_opposite = false) {
  World w;
  w.source = "test";
  const std::vector<Eigen::Vector2d> mid{{0, 0}, {100, 0}, {200, 0}}, right_edge{{0, -3.5}, {100, -3.5}, {200, -3.5}},
      left_edge{{0, 3.5}, {100, 3.5}, {200, 3.5}};
  w.lanes.push_back(road_lane("right", mid, right_edge, 20.0));
  if (left_opposite)
    w.lanes.push_back(road_lane("left", {{200, 0}, {100, 0}, {0, 0}}, {{200, 3.5}, {100, 3.5}, {0, 3.5}}, 20.0));
  else
    w.lanes.push_back(road_lane("left", left_edge, mid, 20.0));
  return w;
}

// Straight at constant speed v along y = y0 (heading 0), states every dt from t = 0 to t_end.
MotionTrack straight(double v, double y0, double t_end, double dt = 0.1, double x0 = 10.0) {
  MotionTrack m;
  for (int k = 0; k * dt <= t_end + 1e-9; ++k)
    m.t.push_back(k * dt), m.x.push_back(x0 + v * k * dt), m.y.push_back(y0), m.heading.push_back(0.0),
        m.v.push_back(v);
  return m;
}

const Footprint kCar{4.508, 1.610, 0.0};

}  // namespace

TEST(Shapes, DistancesAndContactTimesMatchTheGeometry) {
  const Shape a = rectangle(4.0, 2.0), b = rectangle(4.0, 2.0, {7.0, 0.0});
  EXPECT_NEAR(distance(a, b), 3.0, 1e-12);                                                 // 7 - 2 - 2
  EXPECT_NEAR(distance(a, rectangle(2.0, 2.0, {5.0, 4.0})), std::hypot(2.0, 2.0), 1e-12);  // corner to corner
  EXPECT_EQ(distance(a, rectangle(1.0, 1.0, {1.5, 0.9}, 0.3)), 0.0);                       // overlapping
  EXPECT_EQ(distance(a, rectangle(1.0, 1.0)), 0.0);                                        // one inside the other
  EXPECT_NEAR(distance(a, circle(1.0, {0.0, 4.0})), 2.0, 1e-12);                           // 4 - 1 (half width) - 1
  EXPECT_NEAR(distance(circle(1.0), circle(0.5, {3.0, 4.0})), 3.5, 1e-12);
  EXPECT_TRUE(contains(a, {1.9, 0.9}));
  EXPECT_FALSE(contains(a, {2.05, 0.0}));
  EXPECT_TRUE(contains(a, {2.05, 0.0}, 0.06));
  // b closing on a at 1.5 m/s: the 3 m gap is gone after 2 s; moving away, never.
  EXPECT_NEAR(*time_to_contact(a, b, {-1.5, 0.0}, 10.0), 2.0, 1e-12);
  EXPECT_FALSE(time_to_contact(a, b, {1.5, 0.0}, 10.0));
  EXPECT_FALSE(time_to_contact(a, b, {-0.2, 0.0}, 10.0));  // 15 s: beyond the horizon
  // Passing beside it 0.5 m clear: no contact.
  EXPECT_FALSE(time_to_contact(a, rectangle(4.0, 2.0, {20.0, 2.5}), {-5.0, 0.0}, 10.0));
  // A circle counts as its circumscribed 16-gon: at most r (1/cos(pi/16) - 1) early.
  const double ttc = *time_to_contact(a, circle(1.0, {6.0, 0.0}), {-1.0, 0.0}, 10.0);
  EXPECT_LE(ttc, 3.0);
  EXPECT_GE(ttc, 3.0 - (1.0 / std::cos(M_PI / 16) - 1.0) - 1e-12);
}

TEST(WorldCheck, CollisionsAgreeWithSeparatingAxesOnEverySample) {
  World w = two_lane_road();
  // A parked car in the right lane at x = 60, and a lead car that starts 20 m ahead at
  // 10 m/s and brakes to a stop at 4 m/s^2 from t = 1 s.
  w.users.push_back({"7", "parkedVehicle", false, {rectangle(4.5, 1.8)}, {{0.0, 60.0, -1.6, 0.05}}});
  RoadUser lead{"12", "car", true, {rectangle(4.6, 1.9)}, {}};
  for (int k = 0; k <= 80; ++k) {
    const double t = 0.1 * k, braking = std::max(0.0, std::min(t, 3.5) - 1.0);
    lead.states.push_back({t, 30.0 + 10.0 * std::min(t, 1.0) + 10.0 * braking - 2.0 * braking * braking, -1.75, 0.0});
  }
  for (const auto& [users, name] :
       {std::pair{std::vector<RoadUser>{w.users.front()}, "parked"}, std::pair{std::vector<RoadUser>{lead}, "lead"}}) {
    World world = w;
    world.users = users;
    const MotionTrack ego = straight(12.0, -1.75, 6.0);
    const MotionFigures m = check_motion(world, ego, kCar);
    // The reference: every 10 ms between states, the states interpolated here and tested by SAT.
    std::optional<double> first;
    for (std::size_t i = 0; i + 1 < ego.size() && !first; ++i)
      for (int j = 0; j < 10 && !first; ++j) {
        const double t = ego.t[i] + (ego.t[i + 1] - ego.t[i]) * j / 10.0;
        const double ex = ego.x[i] + (ego.x[i + 1] - ego.x[i]) * j / 10.0;
        const RoadUser& u = users.front();
        double ux = u.states.front().x, uy = u.states.front().y, uh = u.states.front().heading;
        if (u.dynamic) {
          std::size_t n = 0;
          while (n + 2 < u.states.size() && u.states[n + 1].t <= t) ++n;
          const double f = (t - u.states[n].t) / (u.states[n + 1].t - u.states[n].t);
          ux = u.states[n].x + f * (u.states[n + 1].x - u.states[n].x), uy = u.states[n].y;
        }
        const double ul = u.id == "7" ? 4.5 : 4.6, uw = u.id == "7" ? 1.8 : 1.9;
        if (sat_overlap(corners(ex, -1.75, 0.0, kCar.length, kCar.width), corners(ux, uy, uh, ul, uw))) first = t;
      }
    ASSERT_TRUE(first) << name;
    ASSERT_TRUE(m.users.collision) << name;
    EXPECT_EQ(m.users.collision->user, users.front().id);
    EXPECT_NEAR(m.users.collision->t, *first, 1e-9) << name;
    EXPECT_EQ(m.users.min_distance, 0.0);
    EXPECT_EQ(m.road.outside_s, 0.0);
  }
  // Beside the parked car in the left lane: no collision, its distance the lateral gap.
  World parked = w;
  parked.users = {w.users.front()};
  const MotionFigures beside = check_motion(parked, straight(12.0, 1.75, 6.0), kCar);
  EXPECT_FALSE(beside.users.collision);
  const Corners car = corners(60.0, -1.6, 0.05, 4.5, 1.8);
  double top = -1e9;
  for (const Eigen::Vector2d& c : car) top = std::max(top, c.y());
  EXPECT_NEAR(*beside.users.min_distance, (1.75 - 0.805) - top, 1e-9);
  EXPECT_FALSE(beside.users.min_ttc);  // passing parallel, never closing on it
}

TEST(WorldCheck, TimeToCollisionAndHeadwayBehindALeadCar) {
  World w = two_lane_road();
  // A lead car at 8 m/s, 30 m ahead (centre to centre) of the ego at 12 m/s.
  RoadUser lead{"3", "car", true, {rectangle(4.5, 1.8)}, {}};
  for (int k = 0; k <= 20; ++k) lead.states.push_back({0.1 * k, 40.0 + 0.8 * k, -1.75, 0.0});
  w.users = {lead};
  const MotionFigures m = check_motion(w, straight(12.0, -1.75, 2.0), kCar);
  // Gap 30 - (4.508 + 4.5) / 2 = 25.496 m at t = 0, closing at 4 m/s; 8 m less after 2 s.
  const double gap0 = 30.0 - 0.5 * (4.508 + 4.5);
  EXPECT_NEAR(*m.users.min_ttc, (gap0 - 8.0) / 4.0, 1e-6);
  EXPECT_NEAR(m.users.min_ttc_at, 2.0, 1e-9);
  EXPECT_NEAR(*m.users.min_headway, (gap0 - 8.0) / 12.0, 1e-6);
  EXPECT_EQ(m.users.min_headway_user, "3");
  EXPECT_NEAR(*m.users.min_distance, gap0 - 8.0, 1e-6);
}

TEST(WorldCheck, TheRoadIsTheUnionOfItsLanes) {
  // A 3.5 m lane change (a cosine over 40 m at 10 m/s) stays on the road and changes lane once.
  MotionTrack change;
  for (int k = 0; k <= 80; ++k) {
    const double t = 0.1 * k, x = 10.0 + 10.0 * t, u = std::clamp((x - 30.0) / 40.0, 0.0, 1.0);
    const double y = -1.75 + 1.75 * (1.0 - std::cos(M_PI * u)), slope = 1.75 * M_PI / 40.0 * std::sin(M_PI * u);
    change.t.push_back(t), change.x.push_back(x), change.y.push_back(y), change.heading.push_back(std::atan(slope));
    change.v.push_back(10.0);
  }
  const MotionFigures m = check_motion(two_lane_road(), change, kCar);
  EXPECT_EQ(m.road.outside_s, 0.0);
  EXPECT_FALSE(m.road.first_outside);
  EXPECT_EQ(m.road.lanes, (std::vector<std::string>{"right", "left"}));
  EXPECT_EQ(m.road.lane_changes, 1);
  EXPECT_TRUE(m.road.against.empty());
  // Into a lane driven the other way: named.
  EXPECT_EQ(check_motion(two_lane_road(true), change, kCar).road.against, std::vector<std::string>{"left"});
  // Drifting off to the left at 0.5 m/s from y = 1.75: the footprint's corner (half width
  // plus the yaw's share) crosses y = 3.5 (+ the 2 cm tolerance) at a time computed here.
  MotionTrack drift;
  const double yaw = std::atan2(0.5, 10.0);
  for (int k = 0; k <= 50; ++k)
    drift.t.push_back(0.1 * k), drift.x.push_back(10.0 + 10.0 * 0.1 * k), drift.y.push_back(1.75 + 0.05 * k),
        drift.heading.push_back(yaw), drift.v.push_back(std::hypot(10.0, 0.5));
  const MotionFigures off = check_motion(two_lane_road(), drift, kCar);
  const double reach = 0.5 * kCar.length * std::sin(yaw) + 0.5 * kCar.width * std::cos(yaw);
  const double t_out = (3.5 + 0.02 - reach - 1.75) / 0.5;
  ASSERT_TRUE(off.road.first_outside);
  EXPECT_NEAR(*off.road.first_outside, t_out, 0.011);  // sampled every 10 ms
  EXPECT_NEAR(off.road.outside_s, 5.0 - t_out, 0.011);
}

TEST(WorldCheck, GoalAndStartConditionsNameWhatFails) {
  World w = two_lane_road();
  w.time_step = 0.1;
  GoalState g;
  g.lanelets = {"left"};
  g.time_step = Range{40, 45};
  g.velocity = Range{9.0, 11.0};
  g.orientation = Range{-0.2 + 2.0 * M_PI, 0.2 + 2.0 * M_PI};  // heading 0, written a turn up
  w.goal = {g};
  const MotionTrack in_left = straight(10.0, 1.75, 5.0);
  const GoalFigures reached = check_goal(w, w.goal, in_left);
  EXPECT_TRUE(reached.reached);
  EXPECT_NEAR(*reached.t, 4.0, 1e-9);
  // Truncated at 3 s: the time steps are never reached, and the text says which it covers.
  const GoalFigures early = check_goal(w, w.goal, straight(10.0, 1.75, 3.0));
  EXPECT_FALSE(early.reached);
  ASSERT_EQ(early.failed.size(), 1u);
  EXPECT_NE(early.failed.front().find("time step [40, 45]: the motion covers steps 0 to 30"), std::string::npos)
      << early.failed.front();
  // In the wrong lane and too fast: position and velocity fail.
  const GoalFigures wrong = check_goal(w, w.goal, straight(13.0, -1.75, 5.0));
  ASSERT_EQ(wrong.failed.size(), 2u);
  EXPECT_NE(wrong.failed[0].find("position: never in lanelet left"), std::string::npos);
  EXPECT_NE(wrong.failed[1].find("velocity [9, 11] m/s"), std::string::npos);
  // Each condition met at some state, never together: in the left lane early, at step 40 in the right one.
  MotionTrack swap = straight(10.0, 1.75, 5.0);
  for (std::size_t i = 30; i < swap.size(); ++i) swap.y[i] = -1.75;
  EXPECT_NE(check_goal(w, w.goal, swap).failed.front().find("never all at one"), std::string::npos);

  w.start = StartState{"planningProblem[id=1]/initialState", {10.0, 1.75}, 0.0, 10.0, 0};
  EXPECT_TRUE(check_start(w, *w.start, in_left).matches);
  MotionTrack away = in_left;
  away.y.front() += 3.0;
  const StartFigures start = check_start(w, *w.start, away);
  EXPECT_FALSE(start.matches);
  EXPECT_NEAR(start.position_error, 3.0, 1e-12);
  ASSERT_EQ(start.failed.size(), 1u);
  EXPECT_NE(start.failed.front().find("position 3 m from planningProblem[id=1]/initialState"), std::string::npos)
      << start.failed.front();
}

namespace {

// A CommonRoad 2020a file: one straight lanelet and the given obstacle elements.
std::string with_obstacles(const std::string& obstacles) {
  return "<commonRoad commonRoadVersion=\"2020a\" timeStepSize=\"0.1\" benchmarkID=\"ZAM_Test-1_1_T-1\">"
         "<lanelet id=\"1\"><leftBound><point><x>0</x><y>2</y></point><point><x>100</x><y>2</y></point></leftBound>"
         "<rightBound><point><x>0</x><y>-2</y></point><point><x>100</x><y>-2</y></point></rightBound></lanelet>" +
         obstacles + "</commonRoad>";
}

std::string state(const std::string& x, int step) {
  return "<position><point><x>" + x +
         "</x><y>0</y></point></position><orientation><exact>0</exact></orientation>"
         "<time><exact>" +
         std::to_string(step) + "</exact></time>";
}

std::string dynamic(const std::string& shape, const std::string& states) {
  return "<dynamicObstacle id=\"9\"><type>car</type><shape>" + shape + "</shape><initialState>" + state("5", 0) +
         "</initialState><trajectory>" + states + "</trajectory></dynamicObstacle>";
}

const std::string kBox = "<rectangle><length>4</length><width>2</width></rectangle>";

std::string refusal(const std::string& xml) {
  try {
    commonroad::parse_document(xml, "bad.xml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(WorldCheck, ShapesOfRoadUsersAreReadAndBadOnesRefused) {
  const std::string shapes =
      "<shapeGroup><circle><radius>0.5</radius><center><x>1</x><y>0</y></center></circle>"
      "<polygon><point><x>-1</x><y>-1</y></point><point><x>0</x><y>-1</y></point><point><x>0</x><y>1</y></point>"
      "</polygon></shapeGroup><rectangle><length>2</length><width>1</width><orientation>0.5</orientation>"
      "<center><x>-2</x><y>0</y></center></rectangle>";
  const commonroad::Document d =
      commonroad::parse_document(with_obstacles(dynamic(shapes, "<state>" + state("6", 1) + "</state>")), "ok.xml");
  const World w = commonroad::world_of(d, std::nullopt);
  ASSERT_EQ(w.users.size(), 1u);
  ASSERT_EQ(w.users.front().shapes.size(), 3u);
  EXPECT_TRUE(w.users.front().shapes[0].circle());
  EXPECT_EQ(w.users.front().shapes[1].vertices.size(), 3u);
  EXPECT_NEAR(w.users.front().states[1].t, 0.1, 1e-12);
  EXPECT_FALSE(w.users.front().at(0.15));  // gone after its last state
  EXPECT_NEAR(w.users.front().at(0.05)->x, 5.5, 1e-12);

  const auto expect_refused = [](const std::string& xml, const std::string& element, const std::string& value) {
    const std::string what = refusal(xml);
    EXPECT_NE(what.find("bad.xml"), std::string::npos) << what;
    EXPECT_NE(what.find(element), std::string::npos) << what;
    EXPECT_NE(what.find(value), std::string::npos) << what;
  };
  expect_refused(with_obstacles(dynamic(kBox, "<state>" + state("nan", 1) + "</state>")),
                 "dynamicObstacle[id=9]/trajectory/state[0]/position/point/x", "\"nan\"");
  expect_refused(
      with_obstacles(dynamic(kBox, "<state>" + state("6", 2) + "</state><state>" + state("7", 1) + "</state>")),
      "dynamicObstacle[id=9]/trajectory/state[1]/time", "1");
  expect_refused(with_obstacles(dynamic("<rectangle><length>4</length><width>0</width></rectangle>", "")),
                 "dynamicObstacle[id=9]/shape/rectangle[0]", "size 0 m");
  expect_refused(with_obstacles(dynamic("<circle><radius>0</radius></circle>", "")),
                 "dynamicObstacle[id=9]/shape/circle[0]", "size 0 m");
  expect_refused(with_obstacles(dynamic("<polygon><point><x>0</x><y>0</y></point><point><x>1</x><y>0</y></point>"
                                        "</polygon>",
                                        "")),
                 "dynamicObstacle[id=9]/shape/polygon[0]", "2 points");
  expect_refused(with_obstacles(dynamic("<polygon><point><x>0</x><y>0</y></point><point><x>1</x><y>0</y></point>"
                                        "<point><x>2</x><y>0</y></point></polygon>",
                                        "")),
                 "dynamicObstacle[id=9]/shape/polygon[0]", "size 0 m");
  expect_refused(with_obstacles("<dynamicObstacle id=\"9\"><type>car</type><initialState>" + state("5", 0) +
                                "</initialState></dynamicObstacle>"),
                 "dynamicObstacle[id=9]/shape", "is missing");
  std::string many;
  for (int k = 1; k <= 100001; ++k) many += "<state>" + state("6", k) + "</state>";
  expect_refused(with_obstacles(dynamic(kBox, many)), "dynamicObstacle[id=9]/trajectory", "100001 states");
}
