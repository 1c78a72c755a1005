// Scenario validation: every rule gives an InputError naming the source, the field and the value.
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/scenario.hpp"

#include <gtest/gtest.h>

#include <functional>

using namespace calmride;
using namespace calmride::scenarios;
using nlohmann::json;

namespace {

json valid() {
  return json{{"name", "t"},
              {"start", {{"x", 0.0}, {"y", 0.0}, {"heading_deg", 0.0}}},
              {"lane_width", 3.5},
              {"vehicle_width", 1.8},
              {"station_spacing", 2.0},
              {"speed_limit_kmh", 50},
              {"initial_speed_kmh", 36},
              {"final_speed_kmh", 40},
              {"segments", json::array({json{{"type", "line"}, {"length", 100.0}},
                                        json{{"type", "arc"}, {"radius", 50.0}, {"angle_deg", 90.0}},
                                        json{{"type", "roundabout"},
                                             {"entry_radius", 15},
                                             {"entry_angle_deg", 30},
                                             {"radius", 16},
                                             {"sweep_deg", 60},
                                             {"exit_radius", 18},
                                             {"exit_angle_deg", 30}}})}};
}

// Expects building a Route from the mutated scenario to fail, with a message
// naming the file, `field` and `value`.
void expect_error(const std::function<void(json&)>& mutate, const std::string& field, const std::string& value) {
  json j = valid();
  mutate(j);
  try {
    Route route(parse_scenario(j, "scenario.json"));
    ADD_FAILURE() << "no error for " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "scenario.json");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.value(), value) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos);
  }
}

}  // namespace

TEST(ScenarioValidation, ValidScenarioParses) {
  const Route route(parse_scenario(valid(), "scenario.json"));
  EXPECT_EQ(route.scenario().primitives.size(), 5u);  // roundabout = 3 arcs
  EXPECT_EQ(route.summary().roundabouts, 1);
}

TEST(ScenarioValidation, MalformedJsonReportsLineAndColumn) {
  try {
    parse_json_text("{\n  \"name\": \"x\",\n  \"start\": {,}\n}", "broken.json");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("broken.json"), std::string::npos) << m;
    EXPECT_NE(m.find("line 3"), std::string::npos) << m;
    EXPECT_NE(m.find("column"), std::string::npos) << m;
  }
}

TEST(ScenarioValidation, MissingFileIsAnInputError) {
  EXPECT_THROW(read_scenario_file("/nonexistent/scenario.json"), InputError);
  EXPECT_THROW(load_scenario("no-such-builtin"), InputError);
}

TEST(ScenarioValidation, WrongTypes) {
  expect_error([](json& j) { j["lane_width"] = "wide"; }, "lane_width", "\"wide\"");
  expect_error([](json& j) { j["segments"][0]["length"] = json::array(); }, "segments[0].length", "[]");
  expect_error([](json& j) { j["start"] = 3; }, "start", "3");
  expect_error([](json& j) { j["segments"] = json::object(); }, "segments", "{}");
  expect_error([](json& j) { j["name"] = 7; }, "name", "7");
}

TEST(ScenarioValidation, NonFiniteNumbers) {
  expect_error([](json& j) { j["lane_width"] = std::numeric_limits<double>::quiet_NaN(); }, "lane_width", "nan");
  expect_error([](json& j) { j["segments"][0]["length"] = std::numeric_limits<double>::infinity(); },
               "segments[0].length", "inf");
  // Text that overflows a double is rejected by the parser with a clear error.
  try {
    parse_json_text(R"({"a": 1e999})", "x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1e999"), std::string::npos) << e.what();
  }
}

TEST(ScenarioValidation, LengthsAndRadiiMustBePositive) {
  expect_error([](json& j) { j["segments"][0]["length"] = 0.0; }, "segments[0].length", "0");
  expect_error([](json& j) { j["segments"][0]["length"] = -5.0; }, "segments[0].length", "-5");
  expect_error([](json& j) { j["segments"][1]["radius"] = 0.0; }, "segments[1].radius", "0");
  expect_error([](json& j) { j["segments"][1]["radius"] = -10.0; }, "segments[1].radius", "-10");
  expect_error([](json& j) { j["segments"][2]["exit_radius"] = -1.0; }, "segments[2].exit_radius", "-1");
  expect_error([](json& j) { j["segments"][1]["radius"] = 1.0; }, "segments[1].radius", "1");  // inside the lane
}

TEST(ScenarioValidation, AnglesWithinOneTurn) {
  expect_error([](json& j) { j["segments"][1]["angle_deg"] = 361.0; }, "segments[1].angle_deg", "361");
  expect_error([](json& j) { j["segments"][1]["angle_deg"] = -400.0; }, "segments[1].angle_deg", "-400");
  expect_error([](json& j) { j["segments"][1]["angle_deg"] = 0.0; }, "segments[1].angle_deg", "0");
  expect_error([](json& j) { j["segments"][2]["sweep_deg"] = -30.0; }, "segments[2].sweep_deg", "-30");
}

TEST(ScenarioValidation, LaneNarrowerThanVehiclePlusMargins) {
  expect_error([](json& j) { j["lane_width"] = 2.0; }, "lane_width", "2");  // 1.8 + 2 * 0.2 = 2.2
  expect_error([](json& j) { j["segments"][1]["lane_width"] = 2.1; }, "segments[1].lane_width", "2.1");
  expect_error([](json& j) { j["safety_margin"] = -0.1; }, "safety_margin", "-0.1");
}

TEST(ScenarioValidation, VehicleWidthDefaultsToTheDefaultCarAndIsCheckedWhenSetLater) {
  json j = valid();
  j.erase("vehicle_width");
  Scenario s = parse_scenario(j, "scenario.json");
  EXPECT_EQ(s.vehicle_width, core::VehicleBody{}.width);
  EXPECT_NEAR(Route(s).y_max_at(0.0), 3.5 / 2.0 - core::VehicleBody{}.width / 2.0 - 0.2, 1e-12);
  s.vehicle_width = 3.2;  // a wider car planned on the same road: 3.2 + 0.4 > 3.5
  try {
    Route route(s);
    ADD_FAILURE() << "a car wider than the lane was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle_width");
    EXPECT_EQ(e.value(), "3.2");
  }
}

TEST(ScenarioValidation, SpeedLimits) {
  expect_error([](json& j) { j["speed_limit_kmh"] = 0.0; }, "speed_limit_kmh", "0");
  expect_error([](json& j) { j["segments"][0]["speed_limit_kmh"] = -30.0; }, "segments[0].speed_limit_kmh", "-30");
  expect_error([](json& j) { j["min_speed_kmh"] = 60.0; }, "min_speed_kmh", "60");
  expect_error(
      [](json& j) {
        j["speed_limits"] =
            json::array({json{{"from", 0}, {"to", 50}, {"speed_limit_kmh", 20}, {"min_speed_kmh", 30}}});
      },
      "speed_limits[0].min_speed_kmh", "30");
  expect_error(
      [](json& j) {
        j["speed_limits"] = json::array({json{{"from", 50}, {"to", 10}, {"speed_limit_kmh", 20}}});
      },
      "speed_limits[0].to", "10");
  expect_error(
      [](json& j) {
        j["speed_limits"] = json::array({json{{"from", 5000}, {"to", 6000}, {"speed_limit_kmh", 20}}});
      },
      "speed_limits[0].from", "5000");
}

TEST(ScenarioValidation, BoundarySpeedsWithinTheLimitsThere) {
  expect_error([](json& j) { j["initial_speed_kmh"] = 80.0; }, "initial_speed_kmh", "80");
  expect_error([](json& j) { j["final_speed_kmh"] = 70.0; }, "final_speed_kmh", "70");
  expect_error(
      [](json& j) {
        j["min_speed_kmh"] = 20.0;
        j["initial_speed_kmh"] = 10.0;
      },
      "initial_speed_kmh", "10");
  expect_error(
      [](json& j) {
        j["speed_limits"] = json::array({json{{"from", 0}, {"to", 20}, {"speed_limit_kmh", 20}}});
      },
      "initial_speed_kmh", "36");
  expect_error([](json& j) { j.erase("initial_speed_kmh"); }, "initial_speed_kmh", "");
}

TEST(ScenarioValidation, StationSpacing) {
  expect_error([](json& j) { j["station_spacing"] = 0.0; }, "station_spacing", "0");
  expect_error([](json& j) { j["station_spacing"] = -2.0; }, "station_spacing", "-2");
  expect_error([](json& j) { j["station_spacing"] = 1000.0; }, "station_spacing", "1000");
}

TEST(ScenarioValidation, UnknownKeysAreErrors) {
  expect_error([](json& j) { j["lane_widht"] = 3.5; }, "lane_widht", "3.5");
  expect_error([](json& j) { j["segments"][1]["radious"] = 3.5; }, "segments[1].radious", "3.5");
  expect_error([](json& j) { j["start"]["heading"] = 0.5; }, "start.heading", "0.5");
  expect_error([](json& j) { j["segments"][0]["type"] = "clothoid"; }, "segments[0].type", "\"clothoid\"");
}

TEST(ScenarioValidation, InitialOffsetWithinTheLane) {
  expect_error([](json& j) { j["initial_offset"] = 2.0; }, "initial_offset", "2");
}

// A recorded road user between its states: linear in position, heading the short way round.
TEST(MovingBox, IsWhereItsStatesPutItAndNowhereOutsideThem) {
  scenarios::MovingBox b;
  b.states = {{0.0, 0.0, 0.0, 3.0}, {1.0, 10.0, 2.0, -3.0}};
  const auto mid = b.at(0.25);
  ASSERT_TRUE(mid.has_value());
  EXPECT_DOUBLE_EQ(mid->x, 2.5);
  EXPECT_DOUBLE_EQ(mid->y, 0.5);
  EXPECT_NEAR(mid->heading, 3.0 + 0.25 * (2.0 * M_PI - 6.0), 1e-12);  // through pi, not through 0
  EXPECT_FALSE(b.at(-0.1).has_value());
  EXPECT_FALSE(b.at(1.1).has_value());
  EXPECT_DOUBLE_EQ(b.at(1.0)->x, 10.0);
  b.states.resize(1);
  EXPECT_DOUBLE_EQ(b.at(50.0)->heading, 3.0);  // a static obstacle stays
}

// A reference's values cannot forge another selection, and any path reads back.
TEST(ScenarioRef, ValuesAreEscapedSoThatNoneForgesASelection) {
  ScenarioRef forged{"dir#1/a%b&c.xml", {}};
  forged.selection.planning_problem = "1&problem=2";
  forged.selection.lanelets = {"7,8", "9&band=0.5"};
  const std::string text = to_string(forged);
  const ScenarioRef back = parse_scenario_ref(text);
  EXPECT_EQ(back.name_or_path, forged.name_or_path) << text;
  EXPECT_EQ(back.selection.planning_problem, forged.selection.planning_problem) << text;
  EXPECT_EQ(back.selection.lanelets, forged.selection.lanelets) << text;
  EXPECT_FALSE(back.selection.centre_band) << text;
  EXPECT_EQ(to_string(ScenarioRef{"a12-exit", {}}), "a12-exit");  // plain names stay as they are
  EXPECT_EQ(to_string(parse_scenario_ref("road.xodr#road=12,7&lane=-1")), "road.xodr#road=12,7&lane=-1");
  EXPECT_THROW(parse_scenario_ref("x.xml#problem=1%2"), InputError);  // a broken escape
}
