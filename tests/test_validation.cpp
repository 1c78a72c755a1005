// Benchmark solutions judged in their scenarios (app::track_trajectory): the accepted
// KS solutions of Guetersloh and Ibbenbueren pass the world checks; planted road users
// are hit by the planned states at the step a separating-axis test here finds, and by
// the car; a truncated solution misses its goal; a start 3 m away is reported.
#include "calmride/core/input_error.hpp"
#include "calmride/drives/trajectory.hpp"
#include "run_service.hpp"
#include "sat_reference.hpp"
#include "scratch.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <string>

using namespace calmride;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";
const std::string kGuetersloh = kData + "DEU_Guetersloh-36_1_T-1.xml",
                  kGueterslohSolution = kData + "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml",
                  kIbbenbueren = kData + "DEU_Ibbenbueren-10_2_T-1.xml",
                  kIbbenbuerenSolution = std::string(CALMRIDE_SOURCE_DIR) +
                                         "/examples/trajectories/solution_KS2_SM1_DEU_Ibbenbueren-10_2_T-1_2020a.xml";

app::TrajectoryRun judged(const std::string& solution, const std::string& scenario, const fs::path& dir) {
  return app::track_trajectory(solution, scenarios::ScenarioRef{scenario, {}}, dir / "lane.csv", app::TrackSpec{});
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

bool has_reason(const tracking::FeasibilityReport& r, const std::string& part) {
  for (const std::string& reason : r.reasons)
    if (reason.find(part) != std::string::npos) return true;
  return false;
}

using test::corners;
using test::Corners;

std::string point_state(double x, double y, double heading, int step) {
  return "<position><point><x>" + std::to_string(x) + "</x><y>" + std::to_string(y) +
         "</y></point></position><orientation><exact>" + std::to_string(heading) +
         "</exact></orientation><time><exact>" + std::to_string(step) +
         "</exact></time><velocity><exact>0</exact></velocity>";
}

}  // namespace

TEST(Validation, AcceptedSolutionsPassTheWorldChecks) {
  const fs::path dir = test::scratch_dir();
  for (const auto& [solution, scenario] :
       {std::pair{kGueterslohSolution, kGuetersloh}, std::pair{kIbbenbuerenSolution, kIbbenbueren}}) {
    const app::TrajectoryRun run = judged(solution, scenario, dir);
    const tracking::FeasibilityReport& r = run.tracked.report;
    ASSERT_TRUE(r.world) << solution;
    const tracking::WorldVerdict& w = *r.world;
    EXPECT_GT(w.road_users, 0);
    EXPECT_FALSE(w.planned.users.collision) << solution;
    ASSERT_TRUE(w.achieved);
    EXPECT_FALSE(w.achieved->users.collision) << solution;
    EXPECT_EQ(w.planned.road.outside_s, 0.0) << solution;
    EXPECT_EQ(w.achieved->road.outside_s, 0.0) << solution;
    ASSERT_TRUE(w.planned.goal && w.achieved->goal);
    EXPECT_TRUE(w.planned.goal->reached) << solution;
    EXPECT_TRUE(w.achieved->goal->reached) << solution;
    ASSERT_TRUE(w.start);
    EXPECT_TRUE(w.start->matches) << solution;
    for (const std::string& reason : r.reasons) {
      EXPECT_EQ(reason.find("lane"), std::string::npos) << reason;
      EXPECT_EQ(reason.find("road"), std::string::npos) << reason;
    }
    // The car driven has the benchmark vehicle's body (vehicle set 2, BMW 320i).
    EXPECT_DOUBLE_EQ(run.car.body_width, 1.610);
  }
  // Ibbenbueren's solution swerves into the lanelets of oncoming traffic: a lane change, warned of.
  const tracking::WorldVerdict w = *judged(kIbbenbuerenSolution, kIbbenbueren, dir).tracked.report.world;
  EXPECT_EQ(w.planned.road.lane_changes, 1);
  EXPECT_EQ(w.planned.road.lanes, (std::vector<std::string>{"31740", "31739", "35413"}));
  EXPECT_EQ(w.planned.road.against, (std::vector<std::string>{"31739", "35413"}));
}

TEST(Validation, PlantedRoadUsersAreHitWhereSeparatingAxesSayAndByTheCar) {
  const fs::path dir = test::scratch_dir();
  const drives::Trajectory tr = drives::read_trajectory(kGueterslohSolution, 0.1);
  // A parked car on the path at state 20, and a car that leads the ego along its path
  // by 1 s and stops at t = 1.5 s (the ego's state 25's place).
  const std::size_t parked_at = 20;
  const std::string parked =
      "<staticObstacle id=\"9001\"><type>parkedVehicle</type><shape><rectangle><length>4.5"
      "</length><width>1.8</width></rectangle></shape><initialState>" +
      point_state(tr.x[parked_at], tr.y[parked_at], tr.heading[parked_at], 0) + "</initialState></staticObstacle>";
  std::string lead =
      "<dynamicObstacle id=\"9002\"><type>car</type><shape><rectangle><length>4.5</length><width>1.8"
      "</width></rectangle></shape><initialState>" +
      point_state(tr.x[10], tr.y[10], tr.heading[10], 0) + "</initialState><trajectory>";
  for (int k = 1; k <= 33; ++k) {
    const std::size_t i = std::min<std::size_t>(k + 10, 25);
    lead += "<state>" + point_state(tr.x[i], tr.y[i], tr.heading[i], k) + "</state>";
  }
  lead += "</trajectory></dynamicObstacle>";
  std::ifstream in(kGuetersloh);
  const std::string original((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = original.find("<planningProblem");
  ASSERT_NE(at, std::string::npos);
  for (const auto& [element, id] : {std::pair{parked, std::string("9001")}, std::pair{lead, std::string("9002")}}) {
    const fs::path scenario = dir / ("planted-" + id + ".xml");
    write(scenario, original.substr(0, at) + element + original.substr(at));
    const app::TrajectoryRun run = judged(kGueterslohSolution, scenario.string(), dir);
    const tracking::WorldVerdict& w = *run.tracked.report.world;
    // The reference: the states and the planted car interpolated every 10 ms here, tested by SAT.
    std::optional<double> first;
    for (std::size_t i = 0; i + 1 < tr.t.size() && !first; ++i)
      for (int j = 0; j < 10 && !first; ++j) {
        const double u = j / 10.0, turn = std::remainder(tr.heading[i + 1] - tr.heading[i], 2.0 * M_PI);
        const Corners ego = corners(tr.x[i] + u * (tr.x[i + 1] - tr.x[i]), tr.y[i] + u * (tr.y[i + 1] - tr.y[i]),
                                    tr.heading[i] + u * turn, 4.508, 1.610);
        const double t = tr.t[i] + u * (tr.t[i + 1] - tr.t[i]);
        std::size_t a = parked_at, b = parked_at;  // the planted car's states around t
        double f = 0.0;
        if (id == "9002") {
          const double step = std::min(t / 0.1, 33.0);
          const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(step), 32);
          a = std::min<std::size_t>(k + 10, 25), b = std::min<std::size_t>(k + 11, 25),
          f = step - static_cast<double>(k);
        }
        const double turn_user = std::remainder(tr.heading[b] - tr.heading[a], 2.0 * M_PI);
        const Corners user = corners(tr.x[a] + f * (tr.x[b] - tr.x[a]), tr.y[a] + f * (tr.y[b] - tr.y[a]),
                                     tr.heading[a] + f * turn_user, 4.5, 1.8);
        if (test::sat_overlap(ego, user)) first = t;
      }
    ASSERT_TRUE(first) << id;
    ASSERT_TRUE(w.planned.users.collision) << id;
    EXPECT_EQ(w.planned.users.collision->user, id);
    EXPECT_NEAR(w.planned.users.collision->t, *first, 1e-6) << id;
    EXPECT_EQ(std::floor(w.planned.users.collision->t / 0.1 + 1e-9), std::floor(*first / 0.1 + 1e-9));  // the step
    ASSERT_TRUE(w.achieved && w.achieved->users.collision) << id;
    EXPECT_EQ(w.achieved->users.collision->user, id);
    EXPECT_NEAR(w.achieved->users.collision->t, *first, 0.3) << id;
    EXPECT_FALSE(run.tracked.report.feasible);
    EXPECT_TRUE(has_reason(run.tracked.report, "collides with road user " + id));
  }
}

TEST(Validation, ATruncatedSolutionMissesItsGoalAndAFarStartIsReported) {
  const fs::path dir = test::scratch_dir();
  std::ifstream in(kGueterslohSolution);
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Truncated after step 20 (its goal is step 33).
  const std::size_t cut = xml.rfind("<ksState>", xml.find("<time>21</time>"));
  const std::size_t end = xml.find("</ksTrajectory>");
  write(dir / "truncated.xml", xml.substr(0, cut) + xml.substr(end));
  const app::TrajectoryRun truncated = judged((dir / "truncated.xml").string(), kGuetersloh, dir);
  const tracking::WorldVerdict& w = *truncated.tracked.report.world;
  EXPECT_FALSE(w.planned.goal->reached);
  ASSERT_FALSE(w.planned.goal->failed.empty());
  EXPECT_NE(w.planned.goal->failed.front().find("time step 33"), std::string::npos) << w.planned.goal->failed.front();
  EXPECT_TRUE(has_reason(truncated.tracked.report, "the planned footprint does not reach the goal"));
  // The whole solution moved 3 m along x (a first state alone moved would kink its path).
  std::string moved = xml;
  for (std::size_t at = moved.find("<x>"); at != std::string::npos; at = moved.find("<x>", at + 3)) {
    const std::size_t stop = moved.find("</x>", at);
    moved.replace(at + 3, stop - at - 3, std::to_string(std::stod(moved.substr(at + 3, stop - at - 3)) + 3.0));
  }
  write(dir / "far.xml", moved);
  const app::TrajectoryRun far = judged((dir / "far.xml").string(), kGuetersloh, dir);
  ASSERT_TRUE(far.tracked.report.world->start);
  EXPECT_FALSE(far.tracked.report.world->start->matches);
  EXPECT_NEAR(far.tracked.report.world->start->position_error, 3.0, 1e-6);
  EXPECT_TRUE(has_reason(far.tracked.report, "does not start at the planning problem's initial state: position 3 m"));
}

TEST(Validation, TheWorldBlocksAreWrittenToFeasibilityJson) {
  const fs::path dir = test::scratch_dir();
  const app::TrajectoryRun run = judged(kGueterslohSolution, kGuetersloh, dir);
  const nlohmann::json j = tracking::to_json(run.tracked.report);
  EXPECT_EQ(j["road_users"]["count"], 5);
  EXPECT_TRUE(j["road_users"]["planned"]["collision"].is_null());
  EXPECT_GT(j["road_users"]["planned"]["min_distance_m"].get<double>(), 0.3);
  EXPECT_TRUE(j["road_users"]["achieved"]["min_ttc_s"].is_number());
  EXPECT_EQ(j["road"]["planned_outside_s"], 0.0);
  EXPECT_EQ(j["road"]["achieved_outside_s"], 0.0);
  EXPECT_EQ(j["road"]["lane_changes"], 0);
  EXPECT_TRUE(j["road"]["lanelets"].is_array());
  EXPECT_EQ(j["goal"]["planned_reached"], true);
  EXPECT_EQ(j["goal"]["achieved_reached"], true);
  EXPECT_TRUE(j["goal"]["failed"].empty());
  EXPECT_EQ(j["start"]["matches"], true);
  // The speed limits along the lane are the lanelets' (50 km/h without a sign here).
  EXPECT_NEAR(run.route->v_max_at(1.0), 50.0 / 3.6, 1e-3);
}

// On an OpenDRIVE road the world is the route's roads' driving lanes, both directions: a lane
// change to the right is one lane change, one to the left runs against the oncoming lane.
TEST(Validation, OpenDriveRoadsAreTheirDrivingLanesInBothDirections) {
  const fs::path dir = test::scratch_dir();
  const std::string road = std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr";
  for (const double side : {-1.0, 1.0}) {  // to lane -2 (right), to lane 1 (left, oncoming)
    std::string csv = "t,x,y,v\n";
    for (int k = 0; k <= 70; ++k) {  // 20 m/s along road 1 (x from 5 m), a 3.75 m shift over x 40 ... 100 m
      const double x = 5.0 + 2.0 * k, u = std::clamp((x - 40.0) / 60.0, 0.0, 1.0);
      csv += std::to_string(0.1 * k) + "," + std::to_string(x) + "," +
             std::to_string(-1.875 + side * 1.875 * (1.0 - std::cos(M_PI * u))) + ",20\n";
    }
    const fs::path file = dir / ("change" + std::to_string(static_cast<int>(side)) + ".csv");
    write(file, csv);
    const app::TrajectoryRun run =
        app::track_trajectory(file.string(), scenarios::ScenarioRef{road, {}}, dir / "lane.csv", app::TrackSpec{});
    ASSERT_TRUE(run.tracked.report.world);
    const tracking::WorldVerdict& w = *run.tracked.report.world;
    EXPECT_EQ(w.road_users, 0);
    EXPECT_FALSE(w.start);
    EXPECT_FALSE(w.planned.goal);
    EXPECT_EQ(w.planned.road.outside_s, 0.0) << side;
    EXPECT_EQ(w.achieved->road.outside_s, 0.0) << side;
    const std::string target = side < 0 ? "road 1 lane -2 s 0" : "road 1 lane 1 s 0";
    EXPECT_EQ(w.planned.road.lanes, (std::vector<std::string>{"road 1 lane -1 s 0", target}));
    EXPECT_EQ(w.planned.road.lane_changes, 1);
    EXPECT_EQ(w.planned.road.against, side < 0 ? std::vector<std::string>{} : std::vector<std::string>{target});
    EXPECT_NEAR(run.route->v_max_at(1.0), 100.0 / 3.6, 1e-3);  // road 1's limit (lane.csv's v_max)
    for (const std::string& reason : run.tracked.report.reasons) EXPECT_EQ(reason.find("lane"), std::string::npos);
  }
}

// DEU_A9-3_1_T-1 (commonroad-io) starts 0.92 m right of its lanelet's centre, outside the car's
// corridor: planned from there, back inside the corridor once the opening closes, and tracked
// without leaving the (opened) lane.
TEST(Validation, AnOffCentreCommonRoadStartIsPlannedAndTrackedFromWhereItIs) {
  app::PlanSpec spec;
  spec.scenario = scenarios::ScenarioRef{kData + "DEU_A9-3_1_T-1.xml", {}};
  spec.objective = planner::Objective::ma;
  spec.weight = 1.0;
  const planner::Plan plan = app::plan(spec);
  app::require_converged(plan);
  const scenarios::Route route = app::route_of(plan, "A9 plan");
  EXPECT_NEAR(plan.rows.front().offset, -0.9157, 1e-3);
  const double opening = route.scenario().start_opening;
  for (const planner::PlanRow& r : plan.rows) {
    EXPECT_GE(r.offset, route.y_min_at(r.s) - 1e-6) << r.s;
    EXPECT_TRUE(r.s < opening || std::abs(r.offset) <= route.y_max_at(r.s) + 1e-6) << r.s;
  }
  EXPECT_LT(plan.metrics.peak_ay, 1.0);  // the smoothstep opening lets it start parallel
  const app::TrackResult tracked = app::track(plan, route, app::TrackSpec{});
  EXPECT_TRUE(tracked.log.completed());
  EXPECT_EQ(tracked.report.lane_departure_time, 0.0);
  EXPECT_TRUE(tracked.report.feasible) << (tracked.report.reasons.empty() ? "" : tracked.report.reasons.front());
}

// A car must stop where its plan stops: with brakes too weak it runs through the stop, a reason;
// the default car stops there.
TEST(Validation, ACarThatRunsThroughItsPlansStopIsInfeasible) {
  const fs::path dir = test::scratch_dir();
  std::string csv = "t,x,y,v\n";
  double x = 0.0, v = 15.0;
  for (int k = 0; k <= 60; ++k) {  // 15 m/s, braking at 4 m/s^2 from t = 2 s to 0.5 m/s
    const double t = 0.1 * k;
    csv += std::to_string(t) + "," + std::to_string(x) + ",0," + std::to_string(v) + "\n";
    const double a = t >= 2.0 ? -4.0 : 0.0;
    x += 0.1 * v + 0.005 * a, v = std::max(0.5, v + 0.1 * a);
  }
  write(dir / "stop.csv", csv);
  app::TrackSpec weak;
  weak.vehicle.max_brake_force = 800.0;  // N: 0.5 m/s^2 for the car
  for (const auto& [spec, runs_through] : {std::pair{app::TrackSpec{}, false}, std::pair{weak, true}}) {
    const app::TrajectoryRun run = app::track_trajectory((dir / "stop.csv").string(), {}, dir / "lane.csv", spec);
    EXPECT_EQ(has_reason(run.tracked.report, "runs through its plan's stop"), runs_through)
        << (run.tracked.report.reasons.empty() ? "" : run.tracked.report.reasons.front());
    EXPECT_EQ(run.tracked.report.end_speed_error > 1.0, runs_through) << run.tracked.report.end_speed_error;
  }
}

// A solution judged in another scenario's world is refused naming both benchmarks.
TEST(Validation, ASolutionIsJudgedOnlyInItsOwnScenario) {
  const fs::path dir = test::scratch_dir();
  try {
    judged(kGueterslohSolution, kIbbenbueren, dir);
    ADD_FAILURE() << "a solution was judged in another scenario";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("solves scenario DEU_Guetersloh-36_1_T-1, not"), std::string::npos) << what;
    EXPECT_NE(what.find("DEU_Ibbenbueren-10_2_T-1 (give its own scenario)"), std::string::npos) << what;
  }
}
