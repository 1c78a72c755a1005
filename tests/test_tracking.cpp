// Tracking: controllers converge, an infeasible plan is flagged with the right
// reason, plan files are validated, runs are deterministic.
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/tracking/feasibility.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/scenarios/surface.hpp"
#include "reference.hpp"
#include "calmride/core/constants.hpp"

#include "test_support.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace calmride;
using namespace calmride::tracking;
namespace fs = std::filesystem;

namespace {

scenarios::Route route_of(const nlohmann::json& segments, double speed_kmh, double lane = 3.5) {
  const nlohmann::json j = {{"name", "test"},
                            {"start", {{"x", 0}, {"y", 0}, {"heading_deg", 0}}},
                            {"vehicle_width", 1.87},
                            {"lane_width", lane},
                            {"station_spacing", 2.0},
                            {"speed_limit_kmh", 200},
                            {"initial_speed_kmh", speed_kmh},
                            {"segments", segments}};
  return scenarios::Route(scenarios::parse_scenario(j, "test"));
}

// Constant speed along the lane centre.
planner::Plan centre_plan(const scenarios::Route& route, double speed) {
  return test::centre_plan(route, [speed](double) { return speed; });
}

class Controllers : public ::testing::TestWithParam<Controller> {};

}  // namespace

TEST_P(Controllers, ConvergeOnAStraightFromAnInitialOffset) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 250}}}), 36.0);
  SimOptions o;
  o.initial_offset = 1.0;
  const SimLog log =
      simulate(centre_plan(route, 10.0), vehicle::VehicleParams{}, vehicle::Model::tire, GetParam(), Gains{}, o);
  ASSERT_TRUE(log.completed()) << log.stop_text();
  EXPECT_NEAR(log.rows.front().lat_error, 1.0, 0.05);
  for (std::size_t k = log.rows.size() - 500; k < log.rows.size(); ++k)
    EXPECT_LT(std::abs(log.rows[k].lat_error), 0.05);
}

TEST_P(Controllers, ConvergeOnACircleFromAnInitialOffset) {
  const scenarios::Route route =
      route_of(nlohmann::json::array({{{"type", "arc"}, {"radius", 40}, {"angle_deg", 300}}}), 36.0);
  SimOptions o;
  o.initial_offset = -0.8;
  const SimLog log =
      simulate(centre_plan(route, 10.0), vehicle::VehicleParams{}, vehicle::Model::tire, GetParam(), Gains{}, o);
  ASSERT_TRUE(log.completed()) << log.stop_text();
  double ay = 0.0;
  for (std::size_t k = log.rows.size() - 200; k < log.rows.size(); ++k) {
    EXPECT_LT(std::abs(log.rows[k].lat_error), 0.1);
    ay += log.rows[k].ay / 200.0;
  }
  EXPECT_NEAR(ay, 100.0 / 40.0, 0.15);  // v^2 / R, averaged over the last 2 s
}

INSTANTIATE_TEST_SUITE_P(All, Controllers,
                         ::testing::Values(Controller::stanley, Controller::pure_pursuit, Controller::lqr),
                         [](const auto& param_info) {
                           std::string n = to_string(param_info.param);
                           n.erase(std::remove(n.begin(), n.end(), '-'), n.end());
                           return n;
                         });

TEST(Feasibility, TooFastForATightArcIsInfeasibleForTheRightReason) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 40}},
                                                                 {{"type", "arc"}, {"radius", 15}, {"angle_deg", 90}},
                                                                 {{"type", "line"}, {"length", 40}}}),
                                          54.0);
  const planner::Plan plan = centre_plan(route, 15.0);  // 15^2 / 15 = 15 m/s^2 > mu g
  const vehicle::VehicleParams params;
  const SimLog log = simulate(plan, params, vehicle::Model::tire, Controller::pure_pursuit, Gains{});
  const FeasibilityReport r = analyse(plan, route, params, log);
  EXPECT_FALSE(r.feasible);
  ASSERT_FALSE(r.reasons.empty());
  EXPECT_NE(r.reasons.front().find(
                "planned accelerations ask the worst wheel for friction use beyond any (a wheel would lift)"),
            std::string::npos)
      << r.reasons.front();
  EXPECT_GT(r.planned.over_friction, 5);
  EXPECT_NEAR(r.planned.peak_combined, 15.0, 0.5);
  EXPECT_EQ(to_json(r)["verdict"], "infeasible");
}

// The closed loop does not depend on the physics step, on either model: LQR
// through an S-bend at 15 m/s, 2 and 5 ms against 1 ms (Bullet's rigid side
// constraint made the raycast car's lateral RMS 39 % larger at 5 ms). Measured:
// raycast 28.1 / 28.7 mm at 1 / 5 ms, tire 27.0 / 23.4 mm (its explicit Fiala force
// loses 10 % of understeer at 5 ms); worst-wheel friction use within 0.012.
TEST(ClosedLoop, TrackingDoesNotDependOnThePhysicsStep) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 40}},
                                                                 {{"type", "arc"}, {"radius", 50}, {"angle_deg", 60}},
                                                                 {{"type", "arc"}, {"radius", 50}, {"angle_deg", -60}},
                                                                 {{"type", "line"}, {"length", 40}}}),
                                          54.0);
  const planner::Plan plan = centre_plan(route, 15.0);
  for (vehicle::Model model : {vehicle::Model::raycast, vehicle::Model::tire}) {
    double rms[3], use[3];
    for (int k = 0; k < 3; ++k) {
      SimOptions o;
      o.physics_dt = (k == 0 ? 1.0 : k == 1 ? 2.0 : 5.0) * 1e-3;
      const SimLog log = simulate(plan, vehicle::VehicleParams{}, model, Controller::lqr, Gains{}, o);
      ASSERT_TRUE(log.completed());
      const FeasibilityReport r = analyse(plan, route, vehicle::VehicleParams{}, log);
      rms[k] = r.rms_lateral_error, use[k] = r.max_friction_use;
    }
    EXPECT_NEAR(rms[1], rms[0], 0.05 * rms[0]) << vehicle::to_string(model);
    EXPECT_NEAR(rms[2], rms[0], 0.15 * rms[0]) << vehicle::to_string(model);
    EXPECT_NEAR(use[2], use[0], 0.02) << vehicle::to_string(model);
  }
}

TEST(Feasibility, AGentlePlanIsFeasibleAndTrackedClosely) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 60}},
                                                                 {{"type", "arc"}, {"radius", 60}, {"angle_deg", 60}},
                                                                 {{"type", "line"}, {"length", 60}}}),
                                          36.0);
  const planner::Plan plan = centre_plan(route, 10.0);
  const vehicle::VehicleParams params;
  const SimLog log = simulate(plan, params, vehicle::Model::tire, Controller::pure_pursuit, Gains{});
  const FeasibilityReport r = analyse(plan, route, params, log);
  EXPECT_TRUE(r.feasible) << (r.reasons.empty() ? "" : r.reasons.front());
  EXPECT_LT(r.rms_lateral_error, 0.1);
  EXPECT_LT(r.rms_speed_error, 0.2);
  EXPECT_EQ(r.lane_departure_time, 0.0);
  EXPECT_NEAR(r.travel_time.achieved, r.travel_time.planned, 0.2);
}

TEST(Tracking, RunsAreByteIdentical) {
  const scenarios::Route route =
      route_of(nlohmann::json::array(
                   {{{"type", "line"}, {"length", 30}}, {{"type", "arc"}, {"radius", 30}, {"angle_deg", -70}}}),
               36.0);
  const planner::Plan plan = centre_plan(route, 10.0);
  const std::string a =
      output::achieved_table(simulate(plan, {}, vehicle::Model::tire, Controller::stanley, Gains{})).text();
  const std::string b =
      output::achieved_table(simulate(plan, {}, vehicle::Model::tire, Controller::stanley, Gains{})).text();
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.substr(0, a.find('\n')),
            "t,x,y,z,heading,roll,pitch,v,ax,ay,yaw_rate,steer,drive_force,brake_force,lat_error,heading_error,speed_"
            "error,friction_use,az");
}

// A log written before achieved.csv had az gets it from second differences of z.
TEST(Tracking, LogsWithoutVerticalAccelerationDeriveItFromHeight) {
  const scenarios::Route route =
      route_of(nlohmann::json::array(
                   {{{"type", "line"}, {"length", 30}}, {{"type", "arc"}, {"radius", 20}, {"angle_deg", -90}}}),
               36.0);
  const SimLog log = simulate(centre_plan(route, 10.0), {}, vehicle::Model::raycast, Controller::stanley, Gains{});
  std::string text = output::achieved_table(log).text(), old;
  for (std::size_t start = 0; start < text.size();) {  // drop the last column
    const std::size_t end = text.find('\n', start);
    const std::string line = text.substr(start, end - start);
    old += line.substr(0, line.rfind(',')) + "\n";
    start = end + 1;
  }
  const fs::path dir = test::scratch_dir();
  std::ofstream(dir / "achieved.csv") << old;
  const SimLog back = output::RunDirectory(dir).read_log();
  ASSERT_EQ(back.rows.size(), log.rows.size());
  double diff = 0.0, size = 0.0;
  for (std::size_t k = 20; k + 1 < log.rows.size(); ++k)
    diff += std::pow(back.rows[k].az - log.rows[k].az, 2), size += std::pow(log.rows[k].az, 2);
  EXPECT_GT(size, 0.0);
  EXPECT_LT(std::sqrt(diff), 0.5 * std::sqrt(size)) << std::sqrt(diff) << " vs " << std::sqrt(size);
}

TEST(PlanFiles, MissingColumnsAndNonIncreasingTimeAreInputErrors) {
  const fs::path dir = test::scratch_dir();
  auto write = [&](const std::string& text) { std::ofstream(dir / "plan.csv") << text; };
  const std::string header = "k,s,t,x,y,heading,offset,v,ax,ay,ax_w,ay_w,curvature,dt\n";
  write("k,s,t,x\n0,0,0,0\n");
  try {
    output::RunDirectory(dir).read_plan();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("column y"), std::string::npos) << e.what();
  }
  write(header + "0,0,0,0,0,0,0,10,0,0,0,0,0,0.2\n1,2,0.2,2,0,0,0,10,0,0,0,0,0,0.2\n2,4,0.2,4,0,0,0,10,0,0,0,0,0,0\n");
  try {
    output::RunDirectory(dir).read_plan();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 4, column t"), std::string::npos) << e.what();
  }
  write(header + "0,0,0,0,0,0,0,10,0,0,0,0,0,0.2\n1,2,abc,2,0,0,0,10,0,0,0,0,0,0\n");
  EXPECT_THROW(output::RunDirectory(dir).read_plan(), InputError);
  write(header + "0,0,0,0,0,0,0,10,0,0,0,0,0,0.2\n1,2,0.2,2,0,0,0,10,0,0,0,0,0,0\n");
  EXPECT_EQ(output::RunDirectory(dir).read_plan().rows.size(), 2u);
  EXPECT_THROW(output::RunDirectory(dir / "missing").read_plan(), InputError);
}

TEST(Gains, UnknownKeysAndBadValuesAreInputErrors) {
  const fs::path file = test::scratch_dir() / "gains.json";
  std::ofstream(file) << R"({"stanley": {"gian": 2}})";
  EXPECT_THROW(read_gains(file.string()), InputError);
  std::ofstream(file) << R"({"stanley": {"gain": -2}})";
  EXPECT_THROW(read_gains(file.string()), InputError);
  std::ofstream(file) << R"({"lqr": {"q_lateral": 2}, "control_dt": 0.02})";
  EXPECT_EQ(read_gains(file.string()).lqr.q_lateral, 2.0);
  EXPECT_THROW(parse_controller("mpcc", "test"), InputError);
}

TEST(PathError, NearestPointLateralAndHeadingErrors) {
  const scenarios::Polyline line({{0.0, 0.0}, {10.0, 0.0}, {10.0, 10.0}});
  const scenarios::PathErrors e = line.errors({4.0, 1.5}, 0.2);
  EXPECT_NEAR(e.along, 4.0, 1e-12);
  EXPECT_NEAR(e.lateral, 1.5, 1e-12);  // left of an east-bound path
  EXPECT_NEAR(e.heading, 0.2, 1e-12);
  const scenarios::PathErrors f = line.errors({11.0, 5.0}, 1.5707963267948966);
  EXPECT_NEAR(f.lateral, -1.0, 1e-12);  // right of the north-bound leg
  EXPECT_NEAR(f.along, 15.0, 1e-12);
  EXPECT_NEAR(line.point_at(12.0).y(), 2.0, 1e-12);
  EXPECT_NEAR(core::wrap_angle(7.0), 7.0 - 2.0 * 3.14159265358979323846, 1e-12);
}

// One field list serves reading, writing, validation and lookup by name.
TEST(Gains, ImplausiblyLargeGainsAreRejected) {
  Gains g;
  g.lqr.q_lateral = 1.7e308;  // overflowed the Riccati iteration into NaN steering before
  try {
    validate(g, "gains.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "lqr.q_lateral");
  }
}

TEST(Gains, FieldListRoundTripsAndNamesBadFields) {
  Gains g;
  g.stanley.gain = 3.25, g.lqr.r_steer = 7.0, g.understeer_feedforward = false;
  const fs::path file = test::scratch_dir() / "gains.json";
  std::ofstream(file) << to_json(g).dump();
  const Gains back = read_gains(file.string());
  EXPECT_EQ(back.stanley.gain, 3.25);
  EXPECT_EQ(back.lqr.r_steer, 7.0);
  EXPECT_FALSE(back.understeer_feedforward);
  EXPECT_EQ(to_json(back), to_json(g));
  EXPECT_EQ(core::find_number(g, "lqr.r_steer"), &g.lqr.r_steer);
  EXPECT_EQ(core::find_number(g, "lqr.nonsense"), nullptr);
  std::ofstream(file) << R"({"longitudinal": {"kp": -1}})";
  try {
    read_gains(file.string());
    FAIL() << "a negative kp must be rejected";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "longitudinal.kp");
    EXPECT_EQ(e.value(), "-1");
  }
  std::ofstream(file) << R"({"lqr": {"r_stear": 2}})";
  EXPECT_THROW(read_gains(file.string()), InputError);  // a typo in a section
  const vehicle::VehicleParams heavy = vehicle::vehicle_params_from_json({{"mass", 2000.0}}, "test");
  EXPECT_EQ(vehicle::vehicle_params_from_json(vehicle::to_json(heavy), "test").mass, 2000.0);
}

namespace {

// A lane-centre plan with stations every d_nom on a route whose curvature steps:
// straight, left arc R 60 m, right arc R 40 m, straight; constant speed.
planner::Plan stepped_curvature_plan(double d_nom, double speed) {
  const nlohmann::json j = {{"name", "steps"},
                            {"start", {{"x", 0}, {"y", 0}, {"heading_deg", 0}}},
                            {"lane_width", 3.5},
                            {"station_spacing", d_nom},
                            {"speed_limit_kmh", 200},
                            {"initial_speed_kmh", speed * 3.6},
                            {"segments", nlohmann::json::array({{{"type", "line"}, {"length", 40}},
                                                                {{"type", "arc"}, {"radius", 60}, {"angle_deg", 90}},
                                                                {{"type", "arc"}, {"radius", 40}, {"angle_deg", -90}},
                                                                {{"type", "line"}, {"length", 60}}})}};
  const scenarios::Route route(scenarios::parse_scenario(j, "steps"));
  return centre_plan(route, speed);
}

// |DFT| of x (sampled every dt) at frequency f, normalised to the amplitude of a sinusoid.
double amplitude_at(const std::vector<double>& x, double dt, double f) {
  double re = 0.0, im = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double phase = core::kTwoPi * f * dt * static_cast<double>(i);
    re += x[i] * std::cos(phase), im -= x[i] * std::sin(phase);
  }
  return 2.0 * std::hypot(re, im) / static_cast<double>(x.size());
}

}  // namespace

// The reference passes every waypoint at its planned time and speed, and its
// curvature is continuous: jumps between samples shrink with the sampling step
// (a jump in the function would not), unlike the waypoint polyline's.
TEST(Reference, PassesTheWaypointsOnScheduleWithContinuousCurvature) {
  const planner::Plan plan = stepped_curvature_plan(2.0, 10.0);
  const internal::Reference coarse(plan, 0.5), fine(plan, 0.05);
  for (std::size_t k = 0; k < plan.rows.size(); ++k) {
    const double s = coarse.waypoint_arc_lengths()[k];
    EXPECT_NEAR((coarse.path().point_at(s) - Eigen::Vector2d(plan.rows[k].x, plan.rows[k].y)).norm(), 0.0, 1e-9) << k;
    const internal::Reference::Sample at = coarse.at(plan.rows[k].t);
    EXPECT_NEAR(at.s, s, 1e-9) << k;
    EXPECT_NEAR(at.v, plan.rows[k].v, 1e-9) << k;
  }
  auto largest_jump = [](const internal::Reference& r, double step) {
    double jump = 0.0;
    for (double s = step; s < r.length(); s += step)
      jump = std::max(jump, std::abs(r.path().curvature_at(s) - r.path().curvature_at(s - step)));
    return jump;
  };
  const double jump_coarse = largest_jump(fine, 0.5), jump_fine = largest_jump(fine, 0.05);
  EXPECT_LT(jump_fine, 0.2 * jump_coarse);  // ~0.1 for a continuous curvature
  // Heading is continuous too, where the waypoint polyline's turns by d / R at each waypoint.
  double heading_jump = 0.0, polyline_turn = 0.0;
  for (double s = 0.05; s < fine.length(); s += 0.05)
    heading_jump =
        std::max(heading_jump,
                 std::abs(std::remainder(fine.path().heading_at(s) - fine.path().heading_at(s - 0.05), core::kTwoPi)));
  for (std::size_t k = 1; k + 1 < plan.rows.size(); ++k)
    polyline_turn = std::max(polyline_turn,
                             std::abs(std::remainder(plan.rows[k].heading - plan.rows[k - 1].heading, core::kTwoPi)));
  EXPECT_NEAR(polyline_turn, 2.0 / 40.0, 1e-3);
  EXPECT_LT(heading_jump, 0.1 * polyline_turn);
  // Between the waypoints the smooth path stays within 2 cm of the polyline here
  // (its largest departures are next to the curvature steps).
  const scenarios::Polyline waypoints([&] {
    std::vector<Eigen::Vector2d> p;
    for (const planner::PlanRow& r : plan.rows) p.emplace_back(r.x, r.y);
    return p;
  }());
  double deviation = 0.0;
  for (double s = 0.0; s < fine.length(); s += 0.05)
    deviation = std::max(deviation, std::abs(waypoints.errors(fine.path().point_at(s), 0.0).lateral));
  EXPECT_LT(deviation, 0.02);
  EXPECT_GT(deviation, 1e-4);  // it is a different curve, not the polyline
}

// No steering at the station-passing frequency v / d_nom: its amplitude is below
// 1% of the steady steer the curves themselves need, for two station spacings.
TEST(Reference, SteeringHasNoComponentAtTheStationFrequency) {
  for (double d_nom : {1.0, 4.0}) {
    const double speed = 10.0;
    const planner::Plan plan = stepped_curvature_plan(d_nom, speed);
    for (Controller c : {Controller::stanley, Controller::lqr, Controller::pure_pursuit}) {
      const SimLog log = simulate(plan, vehicle::VehicleParams{}, vehicle::Model::tire, c, Gains{}, SimOptions{});
      ASSERT_TRUE(log.completed()) << log.stop_text();
      // The steady part of the left arc: 40 m + 20 m in to 40 m + 80 m in.
      std::vector<double> steer;
      const double dt = log.rows[1].t - log.rows[0].t;
      for (const LogRow& r : log.rows)
        if (r.t > 6.0 && r.t < 12.0) steer.push_back(r.steer);
      double mean = 0.0;
      for (double v : steer) mean += v / static_cast<double>(steer.size());
      for (double& v : steer) v -= mean;
      const double station = amplitude_at(steer, dt, speed / d_nom);
      EXPECT_LT(station, 0.01 * std::abs(mean))
          << to_string(c) << " d_nom " << d_nom << ": " << station << " rad vs " << mean;
    }
  }
}

// A plan whose curvature jumps between stations understates its own lateral
// acceleration; the verdict says so (a warning), also of the friction the
// continuous path needs when that is beyond the limit (the tracker drives that
// path: the closed loop judges it). A plan along the arcs' centre line does not warn.
TEST(Feasibility, CurvatureJumpsBetweenStationsAreReported) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 60}},
                                                                 {{"type", "arc"}, {"radius", 80}, {"angle_deg", 40}},
                                                                 {{"type", "line"}, {"length", 60}}}),
                                          54.0);
  const vehicle::VehicleParams params;
  const PlannedLimits smooth = check_planned_limits(centre_plan(route, 15.0), params, 1.0);
  EXPECT_NEAR(smooth.peak_lateral, 225.0 / 80.0, 0.1);
  // The road's own curvature step (line to arc) costs the C2 path about 9%.
  EXPECT_LT(smooth.path_peak_lateral, FeasibilityThresholds{}.max_path_lateral_ratio * smooth.peak_lateral);

  // One waypoint on the straight 0.1 m to the left: a heading kink of about 0.1 rad
  // over 4 m. The per-segment figure spreads each heading change over one segment.
  auto spiked = [&](double offset, double speed) {
    std::vector<double> s, offsets, speeds;
    for (const scenarios::Station& st : route.stations())
      s.push_back(st.s), offsets.push_back(std::abs(st.s - 30.0) < 0.5 ? offset : 0.0), speeds.push_back(speed);
    return planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                                  planner::initial_previous_point(route, planner::KinematicsModel::paper));
  };
  const planner::Plan mild = spiked(0.05, 10.0);
  const SimLog log = simulate(mild, params, vehicle::Model::tire, Controller::pure_pursuit, Gains{});
  const FeasibilityReport r = analyse(mild, route, params, log);
  EXPECT_GT(r.planned.path_peak_lateral, FeasibilityThresholds{}.max_path_lateral_ratio * r.planned.peak_lateral);
  EXPECT_LT(r.planned.path_peak_lateral, r.planned.mu_g);
  EXPECT_NEAR(r.planned.path_peak_lateral_time, 3.0, 0.25);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings.front().find("curvature jumps between stations"), std::string::npos) << r.warnings.front();
  EXPECT_EQ(to_json(r)["warnings"].size(), 1u);

  const planner::Plan fast_plan = spiked(0.3, 15.0);
  const FeasibilityReport fast = analyse(
      fast_plan, route, params, simulate(fast_plan, params, vehicle::Model::tire, Controller::pure_pursuit, Gains{}));
  EXPECT_GT(fast.planned.path_peak_lateral, fast.planned.mu_g);
  EXPECT_GT(fast.planned.path_peak_friction_use, 1.0);
  EXPECT_FALSE(fast.feasible);
  ASSERT_EQ(fast.warnings.size(), 1u);  // both findings about the path in one warning
  EXPECT_NE(fast.warnings.front().find("the continuous path through the waypoints needs"), std::string::npos);
  EXPECT_NE(fast.warnings.front().find("curvature jumps between stations"), std::string::npos);
  EXPECT_NE(fast.warnings.front().find("quasi-steady car"), std::string::npos);
  // The plan states 33 m/s^2 on the kink's segments: that, not the path, fails it (the car cuts the kink).
  ASSERT_EQ(fast.reasons.size(), 1u);
  EXPECT_EQ(fast.reasons.front().find("planned accelerations ask the worst wheel for friction use"), 0u)
      << fast.reasons.front();
}

namespace {
// Mean of a log column over t in [t0, t1].
template <class Get>
double mean_over(const SimLog& log, double t0, double t1, const Get& get) {
  double sum = 0.0;
  int n = 0;
  for (const LogRow& r : log.rows)
    if (r.t >= t0 && r.t <= t1) sum += get(r), ++n;
  return n ? sum / n : 0.0;
}

SimLog drive_on(const scenarios::Route& route, double speed) {
  SimOptions o;
  if (!route.flat()) o.surface = std::make_shared<const scenarios::RoadSurface>(route);
  return simulate(centre_plan(route, speed), vehicle::VehicleParams{}, vehicle::Model::tire, Controller::stanley,
                  Gains{}, o);
}
}  // namespace

TEST(RoadSurface, ConstantGradeNeedsTheWeightsComponentInDriveForce) {
  // At constant speed on a 5 % grade the drive must add m g sin(atan 0.05) to what the flat road needs.
  const double speed = 15.0, grade = 0.05;
  const auto segments = [&](double g) {
    return nlohmann::json::array({{{"type", "line"}, {"length", 500}, {"grade_percent", g * 100}}});
  };
  const scenarios::Route flat = route_of(segments(0.0), speed * 3.6), up = route_of(segments(grade), speed * 3.6);
  ASSERT_TRUE(flat.flat());
  ASSERT_FALSE(up.flat());
  const SimLog on_flat = drive_on(flat, speed), on_grade = drive_on(up, speed);
  ASSERT_TRUE(on_flat.completed() && on_grade.completed());
  const auto drive = [](const LogRow& r) { return r.drive_force - r.brake_force; };
  const double extra = mean_over(on_grade, 10, 25, drive) - mean_over(on_flat, 10, 25, drive);
  const vehicle::VehicleParams p;
  const double expected = p.mass * core::kGravity * std::sin(std::atan(grade));
  EXPECT_NEAR(extra, expected, 0.03 * expected);
  // The car climbs the grade: 5 % of the distance, and its chassis reads g sin(grade) more forward
  // force than on the flat (both include the body's static pitch; the drive force pitches it a little more).
  const LogRow& last = on_grade.rows.back();
  EXPECT_NEAR(last.z - on_grade.rows.front().z, grade * (last.x - on_grade.rows.front().x), 0.05);
  const auto fx = [](const LogRow& r) { return r.specific_force.x(); };
  EXPECT_NEAR(mean_over(on_grade, 10, 25, fx) - mean_over(on_flat, 10, 25, fx),
              core::kGravity * std::sin(std::atan(grade)), 0.03);
  EXPECT_NEAR(mean_over(on_flat, 10, 25, [](const LogRow& r) { return r.specific_force.z(); }), core::kGravity, 0.01);
}

TEST(RoadSurface, BankedCurveAtItsBalanceSpeedFeelsNoLateralForce) {
  // A left curve of 100 m radius banked 5 degrees inward: at v = sqrt(g R tan 5 deg) the road's
  // normal force alone turns the car, so the chassis' lateral specific force is near zero.
  const double radius = 100.0, bank = 5.0 * core::kDegree;
  const double speed = std::sqrt(core::kGravity * radius * std::tan(bank));
  const auto segments = [&](double bank_deg) {
    return nlohmann::json::array({{{"type", "line"}, {"length", 60}},
                                  {{"type", "arc"}, {"radius", radius}, {"angle_deg", 150}, {"bank_deg", bank_deg}},
                                  {{"type", "line"}, {"length", 60}}});
  };
  const SimLog banked = drive_on(route_of(segments(-5.0), speed * 3.6), speed),
               flat = drive_on(route_of(segments(0.0), speed * 3.6), speed);
  ASSERT_TRUE(banked.completed() && flat.completed());
  // The middle of the arc, clear of the bank's ramps.
  const double t0 = (60.0 + 40.0) / speed, t1 = (60.0 + radius * 150 * core::kDegree - 40.0) / speed;
  const auto lateral = [](const LogRow& r) { return r.specific_force.y(); };
  // On the flat the body also rolls out of the curve, and its y axis then reads part of gravity too.
  const double roll = mean_over(flat, t0, t1, [](const LogRow& r) { return r.roll; });
  EXPECT_NEAR(mean_over(flat, t0, t1, lateral),
              speed * speed / radius * std::cos(roll) + core::kGravity * std::sin(roll), 0.02);
  EXPECT_LT(std::abs(mean_over(banked, t0, t1, lateral)), 0.05 * speed * speed / radius);
  // The horizontal (planar) lateral acceleration is the same v^2/R on both: D_MS stays horizontal.
  const auto ay = [](const LogRow& r) { return r.ay; };
  EXPECT_NEAR(mean_over(banked, t0, t1, ay), mean_over(flat, t0, t1, ay), 0.02);
}

TEST(RoadSurface, PlannedLimitsCountGradeAndBank) {
  const vehicle::VehicleParams params;
  const double g = core::kGravity;
  // A 40 m curve at 20 m/s: 10 m/s^2 lateral, beyond mu g. Banked 8 degrees inward (all along), the tyres need less.
  const auto curve = [](double bank_deg) {
    return route_of(
        nlohmann::json::array({{{"type", "arc"}, {"radius", 40}, {"angle_deg", 90}, {"bank_deg", bank_deg}}}), 72.0);
  };
  const scenarios::Route flat_curve = curve(0.0), banked_curve = curve(-8.0);
  const PlannedLimits flat = check_planned_limits(centre_plan(flat_curve, 20.0), params, 1.0, &flat_curve);
  const PlannedLimits banked = check_planned_limits(centre_plan(banked_curve, 20.0), params, 1.0, &banked_curve);
  ASSERT_GT(flat.peak_lateral, params.max_lateral_acceleration());
  EXPECT_NEAR(flat.peak_road_combined, flat.peak_combined, 1e-12);
  const double ay = flat.peak_lateral, phi = -8.0 * core::kDegree;
  EXPECT_NEAR(banked.peak_road_combined,
              std::abs(ay * std::cos(phi) + g * std::sin(phi)) * g / (g * std::cos(phi) - ay * std::sin(phi)), 0.02);
  EXPECT_NEAR(banked.max_bank, 8.0 * core::kDegree, 1e-9);
  EXPECT_GT(flat.over_friction, 0);
  EXPECT_LT(banked.peak_road_combined, params.max_lateral_acceleration());
  EXPECT_EQ(banked.over_friction, 0);

  // Accelerating at what the drive can give on the flat, minus 0.3 m/s^2: on a 10 % climb it cannot.
  const auto straight = [](double grade_pct) {
    return route_of(nlohmann::json::array({{{"type", "line"}, {"length", 200}, {"grade_percent", grade_pct}}}), 36.0);
  };
  const double v0 = 10.0, a = (params.drive_force_limit(12.0) - params.resistance(12.0)) / params.mass - 0.3;
  const auto accelerating = [&](const scenarios::Route& r) {
    return test::centre_plan(r, [&](double s) { return std::min(std::sqrt(v0 * v0 + 2.0 * a * s), 13.0); });
  };
  const scenarios::Route level = straight(0.0), climb = straight(10.0);
  EXPECT_EQ(check_planned_limits(accelerating(level), params, 1.0, &level).over_drive, 0);
  const PlannedLimits up = check_planned_limits(accelerating(climb), params, 1.0, &climb);
  EXPECT_GT(up.over_drive, 0);
  EXPECT_NEAR(up.max_grade, 0.10, 1e-9);
}

// The closed loop step by step: following the same plan again changes nothing
// (the log is byte-identical to one simulate), and a new plan 0.4 m to the left
// takes over without a jump in the commands.
TEST(ClosedLoop, SwitchingPlansKeepsTheCarAndTheControllers) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 80}},
                                                                 {{"type", "arc"}, {"radius", 60}, {"angle_deg", 60}},
                                                                 {{"type", "line"}, {"length", 80}}}),
                                          54.0);
  const planner::Plan plan = centre_plan(route, 15.0);
  const SimLog whole = simulate(plan, vehicle::VehicleParams{}, vehicle::Model::tire, Controller::stanley, Gains{});
  ClosedLoop loop(plan, vehicle::VehicleParams{}, vehicle::Model::tire, Controller::stanley, Gains{});
  ASSERT_TRUE(loop.run_until(4.0));
  EXPECT_NEAR(loop.state().t, 4.0, 1e-9);
  loop.follow(plan, true);
  loop.run_until(std::numeric_limits<double>::infinity());
  const SimLog pieces = loop.finish();
  ASSERT_EQ(pieces.rows.size(), whole.rows.size());
  for (std::size_t k = 0; k < whole.rows.size(); ++k) {
    ASSERT_EQ(pieces.rows[k].x, whole.rows[k].x) << k;
    ASSERT_EQ(pieces.rows[k].steer_command, whole.rows[k].steer_command) << k;
  }
  EXPECT_TRUE(pieces.completed());

  // From t = 4 s a plan 0.4 m left of the lane centre, with the same times.
  std::vector<double> s, offsets, speeds;
  for (const scenarios::Station& st : route.stations())
    s.push_back(st.s), offsets.push_back(0.4), speeds.push_back(15.0);
  const planner::Plan left =
      planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                             planner::initial_previous_point(route, planner::KinematicsModel::paper));
  ClosedLoop switching(plan, vehicle::VehicleParams{}, vehicle::Model::tire, Controller::stanley, Gains{});
  ASSERT_TRUE(switching.run_until(4.0));
  const double steer_before = switching.log().rows.back().steer_command;
  switching.follow(left, true);
  switching.run_until(std::numeric_limits<double>::infinity());
  const SimLog moved = switching.finish();
  ASSERT_TRUE(moved.completed());
  // The first command after the switch differs by what 0.4 m of lateral error asks of Stanley, not by a reset.
  const auto after =
      std::find_if(moved.rows.begin(), moved.rows.end(), [](const LogRow& r) { return r.t > 4.0 + 1e-9; });
  ASSERT_NE(after, moved.rows.end());
  EXPECT_LT(std::abs(after->steer_command - steer_before), 0.2);
  EXPECT_LT(std::abs(moved.rows.back().lat_error), 0.05);  // settled on the new plan
  for (const LogRow& r : moved.rows)
    if (r.t > 4.0) {
      EXPECT_LT(std::abs(r.lat_error), 0.45);
    }
}

// A continuous plan is tracked on its own G2 path: through every waypoint with
// the row's heading and curvature, continuous in between. Measured here against
// the cubic spline the same waypoints get as a paper plan: at the road's own
// line-arc curvature step (0.025 1/m) the G2 path's largest change between
// samples is 0.0076 1/m (spline 0.0042) and its peak v^2 kappa 1.09 x the
// stated peak (spline 1.05): the path model is not final (docs/PLANNER.md).
TEST(Reference, ContinuousPlansAreTrackedOnTheirOwnG2Path) {
  const scenarios::Route route = route_of(nlohmann::json::array({{{"type", "line"}, {"length", 30}},
                                                                 {{"type", "arc"}, {"radius", 40}, {"angle_deg", 90}},
                                                                 {{"type", "line"}, {"length", 30}}}),
                                          54.0);
  std::vector<double> s, offsets, speeds;
  for (const scenarios::Station& st : route.stations())
    s.push_back(st.s), offsets.push_back(0.3 * std::sin(st.s / 15.0)), speeds.push_back(10.0);
  const planner::Plan plan =
      planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                             planner::initial_previous_point(route, planner::KinematicsModel::continuous),
                             planner::KinematicsModel::continuous);
  const internal::Reference ref(plan);
  const scenarios::Polyline& path = ref.path();
  for (std::size_t k = 0; k < plan.rows.size(); ++k) {
    const double at = ref.waypoint_arc_lengths()[k];
    EXPECT_LT((path.point_at(at) - Eigen::Vector2d(plan.rows[k].x, plan.rows[k].y)).norm(), 1e-9) << k;
    EXPECT_NEAR(path.heading_at(at), plan.rows[k].heading, 1e-9) << k;
    EXPECT_NEAR(path.curvature_at(at), plan.rows[k].curvature, 1e-9) << k;
  }
  const std::vector<double>& arc = path.arc_lengths();
  double worst_step = 0.0;
  for (std::size_t i = 1; i < arc.size(); ++i)
    worst_step = std::max(worst_step, std::abs(path.curvature_at(arc[i]) - path.curvature_at(arc[i - 1])));
  EXPECT_LT(worst_step, 0.01);  // 1/m between samples <= 0.5 m apart, across waypoints too
  double stated = 0.0;
  for (const planner::PlanRow& r : plan.rows) stated = std::max(stated, std::abs(r.ay));
  EXPECT_LT(ref.peak_lateral_acceleration(), 1.1 * stated);  // measured 1.092
}

// Smooth start: on a road that starts in a curve, the continuous model's
// previous waypoint lies on the lane's osculating circle, so the first
// segment's a_y is the lane's v^2 kappa (the paper's lies on the tangent: half of it).
TEST(Kinematics, AContinuousPlanStartsWithTheLanesCurvature) {
  const scenarios::Route route = route_of(
      nlohmann::json::array({{{"type", "arc"}, {"radius", 50}, {"angle_deg", 60}}, {{"type", "line"}, {"length", 40}}}),
      54.0);
  std::vector<double> s, offsets, speeds;
  for (const scenarios::Station& st : route.stations())
    s.push_back(st.s), offsets.push_back(0.0), speeds.push_back(12.0);
  const auto plan_in = [&](planner::KinematicsModel model) {
    return planner::assemble_plan(route, planner::Objective::ma, 1.0, {}, s, offsets, speeds,
                                  planner::initial_previous_point(route, model), model);
  };
  const planner::Plan continuous = plan_in(planner::KinematicsModel::continuous),
                      paper = plan_in(planner::KinematicsModel::paper);
  EXPECT_NEAR(continuous.rows[0].ay, 144.0 / 50.0, 0.005 * 144.0 / 50.0);
  EXPECT_NEAR(continuous.rows[0].curvature, 1.0 / 50.0, 1e-4);
  EXPECT_NEAR(paper.rows[0].ay, 0.5 * 144.0 / 50.0, 0.05 * 144.0 / 50.0);
}

// A thresholds file written for the earlier planned check says what replaced it.
TEST(Feasibility, TheRemovedFrictionMarginIsNamed) {
  try {
    thresholds_from_json(nlohmann::json{{"friction_margin", 1.0}}, "th.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "friction_margin");
    EXPECT_NE(std::string(e.what()).find("max_friction_use"), std::string::npos) << e.what();
  }
}
