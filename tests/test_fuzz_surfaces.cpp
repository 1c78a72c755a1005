// Seeded fuzzing in process of the input surfaces added since the file fuzzer
// (test_fuzz.cpp): OpenDRIVE attributes, the external planner's answers and
// disturbance settings, 2 000 cases each. Every case either gives a usable result
// (finite, within its documented limits) or an InputError naming its source:
// never another exception, never a non-finite value passed on. CI runs it under
// AddressSanitizer and UndefinedBehaviorSanitizer too (scripts/test-sanitizers.sh),
// where a read out of bounds or an overflowing cast ends the case. Deterministic:
// fixed seeds and case counts.
#include "calmride/core/input_error.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "calmride/scenarios/world_check.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "route_invariants.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/tracking/disturbances.hpp"
#include "planner_protocol.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace calmride;
using nlohmann::json;

namespace {

constexpr int kCases = 2000;

// Values no well-formed file holds, and some it does.
const std::vector<std::string>& nasty_numbers() {
  static const std::vector<std::string> v = {"1e300",    "-1e300", "nan", "inf",  "-inf", "1e-300",     "-150000",
                                             "1e17",     "0",      "-1",  "",     "abc",  "2147483648", "1e154",
                                             "&#27;[2J", "&#10;",  "0.5", "-0.5", "3.5",  "1e5"};
  return v;
}

template <class T>
const T& pick(const std::vector<T>& v, std::mt19937& rng) {
  return v[std::uniform_int_distribution<std::size_t>(0, v.size() - 1)(rng)];
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One to three attribute values of `xml` replaced by nasty ones.
std::string mutate_attributes(std::string xml, std::mt19937& rng) {
  std::vector<std::size_t> quotes;  // the opening quote of each attribute value
  for (std::size_t at = xml.find("=\""); at != std::string::npos; at = xml.find("=\"", at + 2))
    quotes.push_back(at + 1);
  const int edits = std::uniform_int_distribution<int>(1, 3)(rng);
  for (int e = 0; e < edits && !quotes.empty(); ++e) {
    const std::size_t open = pick(quotes, rng), close = xml.find('"', open + 1);
    if (close == std::string::npos) continue;
    xml.replace(open + 1, close - open - 1, pick(nasty_numbers(), rng));
    quotes.clear();
    for (std::size_t at = xml.find("=\""); at != std::string::npos; at = xml.find("=\"", at + 2))
      quotes.push_back(at + 1);
  }
  return xml;
}

bool finite_route(const scenarios::Route& route) {
  if (!(route.length() > 0.0) || !std::isfinite(route.length())) return false;
  for (const scenarios::Station& s : route.stations())
    if (!std::isfinite(s.centre.x) || !std::isfinite(s.centre.y) || !std::isfinite(s.centre.heading) ||
        !std::isfinite(s.centre.curvature) || !std::isfinite(s.y_min) || !std::isfinite(s.y_max) || !(s.v_max > 0.0) ||
        !std::isfinite(s.v_max))
      return false;
  return true;
}

}  // namespace

// Mutated attributes of the built-in exit ramp: a finite route or an InputError.
TEST(FuzzSurfaces, OpenDriveAttributes) {
  const std::string base = read_text(std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr");
  ASSERT_FALSE(base.empty());
  std::mt19937 rng(20261223);
  int routes = 0, refused = 0;
  for (int k = 0; k < kCases; ++k) {
    const std::string xml = mutate_attributes(base, rng);
    try {
      scenarios::Scenario s;
      s.source = "case" + std::to_string(k) + ".xodr";
      s.name = "fuzz";
      scenarios::opendrive::import_route(scenarios::opendrive::parse_network(xml, s.source), {}, s);
      s.initial_speed = 10.0;
      const scenarios::Route route(std::move(s));
      EXPECT_TRUE(finite_route(route)) << "case " << k;
      calmride::test::expect_continuous(route, "case " + std::to_string(k));
      ++routes;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("case" + std::to_string(k)), std::string::npos) << e.what();
      ++refused;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "case " << k << ": " << e.what();
    }
  }
  EXPECT_GT(routes, kCases / 20);  // the mutations reach the import, not only the parser
  EXPECT_GT(refused, kCases / 20);
  std::printf("OpenDRIVE: %d routes, %d refused\n", routes, refused);
}

namespace {
// One to three element texts of `xml` replaced by nasty values, and at times a point
// or a successor removed (bounds of unequal length, a chain that does not link).
std::string mutate_elements(std::string xml, std::mt19937& rng) {
  const int edits = std::uniform_int_distribution<int>(1, 3)(rng);
  for (int e = 0; e < edits; ++e) {
    std::vector<std::size_t> texts;  // the start of each element text: after '>', before "</"
    for (std::size_t at = xml.find("</"); at != std::string::npos; at = xml.find("</", at + 2)) {
      const std::size_t open = xml.rfind('>', at);
      if (open != std::string::npos && open + 1 < at && xml.find('<', open) == at) texts.push_back(open + 1);
    }
    const int kind = std::uniform_int_distribution<int>(0, 5)(rng);
    if (kind == 0 || texts.empty()) {
      const std::string tag = kind == 0 ? "<point>" : "<successor";
      std::vector<std::size_t> starts;
      for (std::size_t at = xml.find(tag); at != std::string::npos; at = xml.find(tag, at + 1)) starts.push_back(at);
      if (starts.empty()) continue;
      const std::size_t from = pick(starts, rng);
      const std::size_t to = xml.find(kind == 0 ? "</point>" : "/>", from);
      xml.erase(from, to - from + (kind == 0 ? 8 : 2));
    } else {
      const std::size_t from = pick(texts, rng);
      xml.replace(from, xml.find('<', from) - from, pick(nasty_numbers(), rng));
    }
  }
  return xml;
}
}  // namespace

// The world checks of a footprint driving the route's centre at 10 m/s: finite figures.
void expect_finite_world_checks(const scenarios::World& world, const scenarios::Route& route, int k) {
  scenarios::MotionTrack track;
  for (const scenarios::Station& st : route.stations()) {
    if (track.size() == 100) break;
    track.t.push_back(st.s / 10.0), track.x.push_back(st.centre.x), track.y.push_back(st.centre.y);
    track.heading.push_back(st.centre.heading), track.v.push_back(10.0);
  }
  const scenarios::MotionFigures m = scenarios::check_motion(world, track, {4.5, 1.8, 0.0});
  EXPECT_TRUE(std::isfinite(m.road.outside_s)) << "case " << k;
  EXPECT_TRUE(!m.users.min_distance || std::isfinite(*m.users.min_distance)) << "case " << k;
  EXPECT_TRUE(!m.users.min_ttc || (*m.users.min_ttc >= 0.0 && *m.users.min_ttc <= 10.0)) << "case " << k;
  EXPECT_TRUE(!m.users.collision || std::isfinite(m.users.collision->t)) << "case " << k;
  EXPECT_TRUE(!world.start || std::isfinite(scenarios::check_start(world, *world.start, track).position_error));
}

// Mutated element texts of the CommonRoad example (planning problem, signs, obstacles) and
// of the real Lanker lanelets (a named chain): a finite, continuous route or an InputError.
TEST(FuzzSurfaces, CommonRoadElements) {
  const std::string example =
      read_text(std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml");
  const std::string lanker =
      read_text(std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/USA_Lanker-1_1_T-1.xml");
  const std::string shapes =  // every road-user shape kind, goal shapes, lanelets and intervals
      read_text(std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/ZAM_Shapes-1_1_T-1.xml");
  ASSERT_FALSE(example.empty() || lanker.empty() || shapes.empty());
  scenarios::RoadSelection chain;
  chain.lanelets = {"3419", "3432", "3440", "3667", "3666", "3489"};
  const scenarios::RoadSelection problem;
  std::mt19937 rng(20261224);
  int routes = 0, refused = 0;
  for (int k = 0; k < kCases; ++k) {
    const bool real = k % 3 == 1;
    const std::string xml = mutate_elements(real         ? lanker
                                            : k % 3 == 0 ? example
                                                         : shapes,
                                            rng),
                      source = "case" + std::to_string(k) + ".xml";
    try {
      const scenarios::commonroad::Document document = scenarios::commonroad::parse_document(xml, source);
      const scenarios::Route route(scenarios::commonroad::import_route(document, real ? chain : problem));
      EXPECT_TRUE(finite_route(route)) << "case " << k;
      expect_finite_world_checks(scenarios::commonroad::world_of(document, std::nullopt), route, k);
      calmride::test::expect_continuous(route, "case " + std::to_string(k));
      for (const scenarios::MovingBox& b : route.scenario().boxes_drawn)
        for (const scenarios::MovingBox::State& st : b.states)
          EXPECT_TRUE(std::isfinite(st.t) && std::isfinite(st.x) && std::isfinite(st.heading)) << "case " << k;
      ++routes;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(source), std::string::npos) << e.what();
      ++refused;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "case " << k << ": " << e.what();
    }
  }
  EXPECT_GT(routes, kCases / 20);
  EXPECT_GT(refused, kCases / 20);
  std::printf("CommonRoad: %d routes, %d refused\n", routes, refused);
}

// Answers built from a good one with fields replaced, dropped or added: parse_answer
// returns a plan with finite rows and increasing time, or says what is wrong.
TEST(FuzzSurfaces, PlannerAnswers) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const scenarios::Polyline lane = scenarios::centre_line(route);
  app::protocol::CarState car;
  car.t = 2.0, car.x = 30.0, car.s = 30.0, car.v = 13.0;
  const std::vector<json> values = {json(1e300),        json(-1e300),  json(0),       json(-1),       json(1e-300),
                                    json("x"),          json(nullptr), json::array(), json::object(), json(true),
                                    json(2147483648.0), json(1e154),   json(-1000.0), json(1000.0),   json(4)};
  std::mt19937 rng(7);
  int plans = 0;
  for (int k = 0; k < kCases; ++k) {
    const bool timed = k % 2 == 1;
    json entries = json::array();
    for (int i = 0; i < 6; ++i)
      entries.push_back(timed ? json{{"t", 2.0 + i}, {"x", 30.0 + 13.0 * i}, {"y", 0.0}, {"v", 13.0}}
                              : json{{"s", 30.0 + 13.0 * i}, {"offset", 0.0}, {"v", 13.0}});
    json answer = {{"type", "plan"}, {"seq", 4}, {timed ? "points" : "stations", entries}};
    for (int e = std::uniform_int_distribution<int>(1, 3)(rng); e > 0; --e) {
      const int where = std::uniform_int_distribution<int>(0, 9)(rng);
      json& list = answer[timed ? "points" : "stations"];
      if (where == 0) {
        answer["seq"] = pick(values, rng);
      } else if (where == 1) {
        answer["type"] = pick(values, rng);
      } else if (where == 2 && list.is_array() && !list.empty()) {
        list.erase(list.size() - 1);
      } else if (list.is_array() && !list.empty()) {
        json& entry = list[std::uniform_int_distribution<std::size_t>(0, list.size() - 1)(rng)];
        if (!entry.is_object() || entry.empty()) continue;
        auto it = entry.begin();
        std::advance(it, std::uniform_int_distribution<long>(0, static_cast<long>(entry.size()) - 1)(rng));
        *it = pick(values, rng);
      }
    }
    const app::protocol::Answer a = app::protocol::parse_answer(answer.dump(), 4, car, route, lane);
    if (!a.plan) {
      EXPECT_FALSE(a.error.empty()) << "case " << k;
      continue;
    }
    ++plans;
    for (std::size_t i = 0; i < a.plan->rows.size(); ++i) {
      const planner::PlanRow& r = a.plan->rows[i];
      EXPECT_TRUE(std::isfinite(r.t) && std::isfinite(r.s) && std::isfinite(r.offset) && std::isfinite(r.v) &&
                  std::isfinite(r.x) && std::isfinite(r.y))
          << "case " << k << " row " << i;
      if (i > 0) {
        EXPECT_GT(r.t, a.plan->rows[i - 1].t) << "case " << k;
      }
    }
    EXPECT_LT(std::abs(a.plan->rows.front().t - car.t), 2.5) << "case " << k;
  }
  EXPECT_GT(plans, kCases / 20);
  std::printf("answers: %d plans, %d refused\n", plans, kCases - plans);
}

// Disturbance settings with values replaced: within their documented limits or an InputError.
TEST(FuzzSurfaces, Disturbances) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  const json base = {
      {"estimation",
       {{"position_noise", 0.02},
        {"heading_noise", 0.01},
        {"speed_noise", 0.1},
        {"accel_noise", 0.1},
        {"position_bias_x", 0.1},
        {"position_bias_y", -0.1},
        {"heading_bias", 0.01},
        {"speed_bias", 0.2},
        {"accel_bias", 0.05},
        {"latency", 0.05}}},
      {"friction_patches", {{{"s_start", 20}, {"s_end", 40}, {"mu", 0.5}}}},
      {"wind_gusts",
       {{{"force_n", 800}, {"t_start", 2}, {"duration", 1}}, {{"force_n", -500}, {"s_start", 50}, {"s_end", 60}}}},
      {"actuators", {{"steer_dead_time", 0.05}, {"drive_dead_time", 0.1}}},
      {"speed_limits", {{{"s_start", 60}, {"s_end", 90}, {"v_max_kmh", 30}, {"revealed_m", 20}}}}};
  const std::vector<json> values = {json(1e160),   json(-1e160), json(1e308),   json(-1),       json(0),   json(1e-300),
                                    json(nullptr), json("x"),    json::array(), json::object(), json(1e5), json(5.0)};
  std::mt19937 rng(11);
  int accepted = 0;
  for (int k = 0; k < kCases; ++k) {
    json doc = base;
    for (int e = std::uniform_int_distribution<int>(1, 2)(rng); e > 0; --e) {
      json* node = &doc;
      while (node->is_object() || node->is_array()) {
        if (node->empty()) break;
        auto it = node->begin();
        std::advance(it, std::uniform_int_distribution<long>(0, static_cast<long>(node->size()) - 1)(rng));
        if (!(it->is_object() || it->is_array()) || std::uniform_int_distribution<int>(0, 4)(rng) == 0) {
          *it = pick(values, rng);
          break;
        }
        node = &*it;
      }
    }
    try {
      const tracking::Disturbances d = tracking::disturbances_from_json(doc, "case" + std::to_string(k));
      tracking::check_on_route(d, route, "case" + std::to_string(k));
      const tracking::EstimationErrors& e = d.estimation;
      for (const double v : {e.position_noise, e.heading_noise, e.speed_noise, e.accel_noise, e.position_bias_x,
                             e.position_bias_y, e.heading_bias, e.speed_bias, e.accel_bias, e.latency})
        EXPECT_TRUE(std::isfinite(v) && std::abs(v) <= 1000.0) << "case " << k << ": " << doc.dump();
      for (const tracking::WindGust& g : d.wind_gusts) EXPECT_LE(std::abs(g.force), 1e5) << "case " << k;
      for (const tracking::FrictionPatch& p : d.friction_patches)
        EXPECT_TRUE(p.friction > 0.0 && p.friction <= 2.0) << "case " << k;
      ++accepted;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("case" + std::to_string(k)), std::string::npos) << err.what();
    } catch (const std::exception& err) {
      ADD_FAILURE() << "case " << k << ": " << err.what() << "\n" << doc.dump();
    }
  }
  EXPECT_GT(accepted, kCases / 20);
  std::printf("disturbances: %d accepted, %d refused\n", accepted, kCases - accepted);
}
