// The receding-horizon planner in the loop (calmride drive) against the same
// planner in the open loop (plan --mode rh), and its re-planning records.
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/output/run_directory.hpp"
#include "run_service.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <fstream>
#include <sstream>

using namespace calmride;

namespace {

app::DriveSpec drive_spec(const std::string& scenario, planner::Objective objective, double weight) {
  app::DriveSpec spec;
  spec.plan.scenario = scenarios::parse_scenario_ref(scenario);
  spec.plan.objective = objective;
  spec.plan.weight = weight;
  spec.plan.request.mode = planner::PlanMode::rh;
  spec.deadline_ms =
      1e9;  // no wall-clock deadline: results must not depend on the machine's speed (sanitizers are 10x slower)
  return spec;
}

using calmride::test::slurp;

}  // namespace

// With exact state estimation and the default car, closing the loop changes the
// plan only by what the car does differently from the plan: each step starts
// from the car's projected state (tracking errors of about 1 cm and 0.01 m/s)
// and its filter states are advanced with the measured accelerations (which
// carry the suspension's motion), not from the previous plan's own prediction.
TEST(DriveLoop, ReproducesTheOpenLoopRecedingHorizonPlanClosely) {
  for (const planner::Objective objective : {planner::Objective::ms, planner::Objective::ma}) {
    const app::DriveSpec spec = drive_spec("s-bend", objective, 2.0);
    const app::DriveResult r = app::drive(spec);
    const planner::Plan open = app::plan(spec.plan);
    ASSERT_TRUE(r.tracked.log.completed());
    const double d_open = objective == planner::Objective::ms ? open.metrics.d_ms : open.metrics.d_ma;
    const double d_loop = objective == planner::Objective::ms ? r.executed.metrics.d_ms : r.executed.metrics.d_ma;
    EXPECT_NEAR(d_loop, d_open, 0.05 * d_open) << planner::to_string(objective);
    EXPECT_NEAR(r.executed.travel_time(), open.travel_time(), 0.01 * open.travel_time());
    // The executed offsets and speeds, at the open loop's stations.
    std::vector<double> s, offsets, speeds;
    for (const planner::PlanRow& row : r.executed.rows)
      s.push_back(row.s), offsets.push_back(row.offset), speeds.push_back(row.v);
    double worst_offset = 0.0, worst_speed = 0.0;
    for (const planner::PlanRow& row : open.rows) {
      const core::Bracket b = core::bracket(s, row.s);
      worst_offset =
          std::max(worst_offset, std::abs(core::lerp(offsets[b.lower], offsets[b.upper], b.fraction) - row.offset));
      worst_speed = std::max(worst_speed, std::abs(core::lerp(speeds[b.lower], speeds[b.upper], b.fraction) - row.v));
    }
    // MA's cost does not see the offset on the straights (no acceleration there either way), so a few
    // centimetres of different start move its offsets more than MS's, whose filtered cost does.
    EXPECT_LT(worst_offset, objective == planner::Objective::ms ? 0.07 : 0.15) << planner::to_string(objective);
    EXPECT_LT(worst_speed, 0.15) << planner::to_string(objective);
    // One re-plan per executed interval, none failed.
    EXPECT_EQ(r.replans.size() + 0, static_cast<std::size_t>(r.executed.receding->steps));
    EXPECT_GT(r.replans.size(), 30u);
    for (const planner::ReplanRecord& p : r.replans) {
      EXPECT_FALSE(p.fallback);
      EXPECT_GT(p.latency_ms, 0.0);
      EXPECT_LT(std::abs(p.jump_offset), 0.1);
    }
  }
}

TEST(DriveLoop, DeterministicAndWrittenAsARunDirectory) {
  const app::DriveSpec spec = drive_spec("urban-corner", planner::Objective::ms, 3.0);
  const std::filesystem::path a = test::scratch_dir("a"), b = test::scratch_dir("b");
  app::write_drive(output::RunDirectory(a), app::drive(spec));
  app::write_drive(output::RunDirectory(b), app::drive(spec));
  for (const char* file : {"plan.csv", "achieved.csv", "wheels.csv", "feasibility.json"})
    EXPECT_EQ(slurp(a / file), slurp(b / file)) << file;
  const nlohmann::json summary = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(summary["mode"], "drive");
  EXPECT_GT(summary["drive"]["replans"].get<int>(), 10);
  EXPECT_EQ(summary["drive"]["fallbacks"].get<int>(), 0);
  EXPECT_NEAR(summary["drive"]["deadline_ms"].get<double>(), 1e9, 1e-3);
  const std::string replans = slurp(a / "replans.csv");
  EXPECT_EQ(
      replans.rfind("t,latency_ms,status,fallback,deadline_miss,s,offset,speed,jump_offset,jump_speed,reason\n", 0),
      0u);
  // The run directory reads back as any tracked run (render, plot and report take it).
  const output::RunDirectory dir(a);
  EXPECT_TRUE(dir.tracked());
  EXPECT_EQ(dir.read_plan().rows.size(), app::drive(spec).executed.rows.size());
}

// A deadline no solve can meet: a late plan is not used while the previous one
// lasts (a fallback), and is used when none is left, so the car never runs out
// of plan; every re-plan counts as a deadline miss.
TEST(DriveLoop, MissedDeadlinesKeepThePreviousPlanWhileItLasts) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ma, 2.0);
  spec.deadline_ms = 1e-6;
  const app::DriveResult r = app::drive(spec);
  EXPECT_TRUE(r.tracked.log.completed());
  int misses = 0, fallbacks = 0;
  for (const planner::ReplanRecord& p : r.replans) misses += p.deadline_miss, fallbacks += p.fallback;
  EXPECT_EQ(misses, static_cast<int>(r.replans.size()));
  EXPECT_GT(fallbacks, static_cast<int>(r.replans.size()) / 2);  // most steps drive on an older plan
  EXPECT_EQ(r.executed.receding->fallbacks, fallbacks);
}

// With a noisy, late estimate the drive completes in its lane; the noise is
// seeded: the same seed gives the same drive, another seed another.
TEST(DriveLoop, NoisyEstimatesAreSeededAndTheCarStaysInItsLane) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ms, 2.0);
  spec.disturbances = {{"estimation",
                        {{"position_noise", 0.02},
                         {"speed_noise", 0.02},
                         {"accel_noise", 0.1},
                         {"speed_bias", 0.05},
                         {"latency", 0.05}}}};
  spec.seed = 7;
  const app::DriveResult a = app::drive(spec), b = app::drive(spec);
  spec.seed = 8;
  const app::DriveResult c = app::drive(spec);
  ASSERT_TRUE(a.tracked.log.completed());
  EXPECT_EQ(a.tracked.report.lane_departure_time, 0.0);
  EXPECT_LT(a.tracked.report.max_lateral_error, 0.3);
  ASSERT_EQ(a.executed.rows.size(), b.executed.rows.size());
  for (std::size_t k = 0; k < a.executed.rows.size(); ++k)
    ASSERT_EQ(a.executed.rows[k].offset, b.executed.rows[k].offset);
  EXPECT_EQ(a.tracked.log.rows.back().x, b.tracked.log.rows.back().x);
  EXPECT_NE(a.tracked.log.rows.back().x, c.tracked.log.rows.back().x);
  // Noisy starts make the plans jump more between re-plans than exact ones.
  const app::DriveResult exact = app::drive(drive_spec("s-bend", planner::Objective::ms, 2.0));
  EXPECT_GT(output::replan_statistics(a.replans)["plan_jump"]["offset_mean_m"].get<double>(),
            2.0 * output::replan_statistics(exact.replans)["plan_jump"]["offset_mean_m"].get<double>());
  // Heading errors enter the paper's plans through the car's course (their first
  // segment's direction); continuous plans start with the followed plan's heading
  // and curvature where the car is, and the controller alone answers them.
  const auto jump = [](const app::DriveResult& r) {
    return output::replan_statistics(r.replans)["plan_jump"]["offset_mean_m"].get<double>();
  };
  for (const planner::KinematicsModel model : {planner::KinematicsModel::paper, planner::KinematicsModel::continuous}) {
    app::DriveSpec heading = drive_spec("s-bend", planner::Objective::ms, 2.0);
    heading.plan.options = {{"kinematics", planner::to_string(model)}};
    const app::DriveResult clean = app::drive(heading);
    heading.disturbances = {{"estimation", {{"heading_noise", 0.01}}}};
    const app::DriveResult biased = app::drive(heading);
    EXPECT_TRUE(biased.tracked.log.completed());
    if (model == planner::KinematicsModel::paper)
      EXPECT_GT(jump(biased), 2.0 * jump(clean));
    else
      EXPECT_LT(jump(biased), 1.2 * jump(clean));
  }
  EXPECT_THROW(tracking::disturbances_from_json({{"estimation", {{"position_nois", 0.1}}}}, "d.json"), InputError);
  EXPECT_THROW(tracking::disturbances_from_json({{"estimation", {{"latency", -1}}}}, "d.json"), InputError);
  // Errors beyond a plausible estimate are refused, naming the field (a 1e160 m bias
  // reached the solver as a non-finite state: SIGSEGV in MUMPS).
  for (const auto& [key, value] : {std::pair{"position_bias_x", 1e160},
                                   {"position_noise", 1e3},
                                   {"heading_bias", -7.0},
                                   {"speed_bias", 1e9},
                                   {"accel_noise", 1e5},
                                   {"latency", 5.0}})
    try {
      tracking::disturbances_from_json({{"estimation", {{key, value}}}}, "d.json");
      ADD_FAILURE() << key << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), std::string("estimation.") + key) << e.what();
    }
  EXPECT_NO_THROW(tracking::disturbances_from_json({{"estimation", {{"position_bias_x", 5.0}}}}, "d.json"));
}

// A wet stretch (mu 0.4) over the roundabout, which the plan at W 6 takes at about
// 5 m/s^2 lateral: the car skids there and the verdict is infeasible. A planner that
// knows the grip (a friction circle of 3 m/s^2 in its constraints, 0.4 g with
// margin for the path between stations) plans a drive that stays feasible.
TEST(DriveDisturbances, AWetPatchAtThePlannedSpeedSkidsAndAPlannerThatKnowsMuDoesNot) {
  app::DriveSpec spec = drive_spec("roundabout", planner::Objective::ms, 6.0);
  const app::DriveResult dry = app::drive(spec);
  EXPECT_TRUE(dry.tracked.report.feasible);
  EXPECT_GT(dry.tracked.report.planned.peak_combined, 4.0);
  spec.disturbances = {{"friction_patches", {{{"s_start", 60}, {"s_end", 105}, {"mu", 0.4}}}}};
  const app::DriveResult wet = app::drive(spec);
  EXPECT_FALSE(wet.tracked.report.feasible);
  EXPECT_GT(wet.tracked.report.skid_time, 0.1);
  EXPECT_GT(wet.tracked.report.max_friction_use, 0.99);
  spec.plan.options = {{"constraints", {{"max_accel", 3.0}}}};
  const app::DriveResult careful = app::drive(spec);
  EXPECT_TRUE(careful.tracked.report.feasible);
  EXPECT_EQ(careful.tracked.report.skid_time, 0.0);
  EXPECT_GT(careful.executed.travel_time(), dry.executed.travel_time());
}

// A speed limit learnt 40 m before it starts: until then the drive is the one
// without it; then the planner brakes later and harder than one that knew it
// from the start, and the car meets the limit in both.
TEST(DriveDisturbances, ASpeedLimitRevealedLateIsMetAfterItComesIntoView) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ms, 2.0);
  const app::DriveResult free = app::drive(spec);
  const auto limit = [](double revealed_m) {
    return nlohmann::json{
        {"speed_limits", {{{"s_start", 120}, {"s_end", 150}, {"v_max_kmh", 20}, {"revealed_m", revealed_m}}}}};
  };
  spec.disturbances = limit(40.0);
  const app::DriveResult late = app::drive(spec);
  spec.disturbances = limit(1000.0);
  const app::DriveResult known = app::drive(spec);
  const auto speed_at = [](const app::DriveResult& r, double s) {
    std::size_t k = 0;
    while (k + 1 < r.executed.rows.size() && r.executed.rows[k + 1].s <= s) ++k;
    return r.executed.rows[k].v;
  };
  EXPECT_NEAR(speed_at(late, 70.0), speed_at(free, 70.0), 1e-9);  // not known yet: the same drive
  EXPECT_LT(speed_at(known, 70.0), speed_at(late, 70.0) - 0.5);   // known: braking already
  for (const app::DriveResult* r : {&late, &known}) {
    EXPECT_TRUE(r->tracked.log.completed());
    for (const planner::PlanRow& row : r->executed.rows)
      if (row.s > 120.5 && row.s < 149.5) {
        EXPECT_LT(row.v, 20.0 / 3.6 + 0.05) << "s = " << row.s;
      }
  }
  const auto hardest_braking = [](const app::DriveResult& r) {
    double a = 0.0;
    for (const planner::PlanRow& row : r.executed.rows) a = std::min(a, row.ax);
    return -a;
  };
  EXPECT_GT(hardest_braking(late), hardest_braking(known) + 0.2);
  // Without revealed_m: when it comes into the preview (v Tp, about 70 m at 50 km/h).
  spec.disturbances = {{"speed_limits", {{{"s_start", 120}, {"s_end", 150}, {"v_max_kmh", 20}}}}};
  const app::DriveResult previewed = app::drive(spec);
  EXPECT_NEAR(speed_at(previewed, 40.0), speed_at(free, 40.0), 1e-9);
  EXPECT_LT(speed_at(previewed, 100.0), speed_at(free, 100.0) - 1.0);
  spec.disturbances = {
      {"speed_limits",
       {{{"s_start", 120}, {"s_end", 400}, {"v_max_kmh", 20}}}}};  // over the route end, below its final speed
  EXPECT_THROW(app::drive(spec), InputError);
}

// A lateral gust pushes the car the way it blows, and harder gusts push it further.
TEST(DriveDisturbances, WindGustsPushTheCarTheWayTheyBlow) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ms, 2.0);
  const auto peak_error = [&](double force) {
    spec.disturbances = {{"wind_gusts", {{{"t_start", 1.0}, {"duration", 1.5}, {"force_n", force}}}}};
    const app::DriveResult r = app::drive(spec);
    double signed_peak = 0.0;
    for (const tracking::LogRow& row : r.tracked.log.rows)
      if (row.t > 1.0 && row.t < 3.0 && std::abs(row.lat_error) > std::abs(signed_peak)) signed_peak = row.lat_error;
    return signed_peak;
  };
  const double calm = peak_error(0.0), left = peak_error(2500.0), right = peak_error(-2500.0),
               strong = peak_error(5000.0);
  EXPECT_LT(std::abs(calm), 0.01);
  EXPECT_GT(left, 0.02);
  EXPECT_LT(right, -0.02);
  EXPECT_GT(strong, 1.5 * left);
}

// Dead time in the steering: the wheels stay still that long after the first
// command (then a first-order lag follows it), and the run directory's car says so.
TEST(DriveDisturbances, ActuatorDeadTimeOverridesTheCars) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ms, 2.0);
  const auto first_response =
      [](const app::DriveResult& r) {  // s from the first steering command to the wheels' first motion
        double commanded = -1.0;
        for (const tracking::LogRow& row : r.tracked.log.rows) {
          if (commanded < 0.0 && std::abs(row.steer_command) > 1e-9) commanded = row.t;
          if (std::abs(row.steer) > 1e-12) return row.t - commanded;
        }
        return -1.0;
      };
  EXPECT_NEAR(first_response(app::drive(spec)), 0.0, 0.0101);
  spec.disturbances = {{"actuators", {{"steer_dead_time", 0.15}}}};
  const app::DriveResult delayed = app::drive(spec);
  EXPECT_TRUE(delayed.tracked.log.completed());
  EXPECT_NEAR(first_response(delayed), 0.15, 0.0101);
  const std::filesystem::path dir = test::scratch_dir();
  app::write_drive(output::RunDirectory(dir), delayed);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(slurp(dir / "vehicle.json"))["steer_dead_time"].get<double>(), 0.15);
  spec.disturbances = {{"actuators", {{"steer_dead_time", 2.0}}}};
  EXPECT_THROW(app::drive(spec), InputError);
  spec.disturbances = {{"friction_patches", {{{"s_start", 60}, {"s_end", 50}, {"mu", 0.4}}}}};
  EXPECT_THROW(app::drive(spec), InputError);
  spec.disturbances = {{"wind_gusts", {{{"t_start", 1.0}, {"force_n", 100}}}}};  // no duration
  EXPECT_THROW(app::drive(spec), InputError);
}

// --target-time over drives: W is searched so the executed travel time meets it.
TEST(DriveLoop, ATargetTimeSearchesTheWeightOverWholeDrives) {
  app::DriveSpec spec = drive_spec("s-bend", planner::Objective::ms, 1.0);
  spec.plan.weight.reset();
  spec.plan.search_start_weight = 1.0;
  spec.plan.request.target_time = 14.0;
  std::vector<std::string> lines;
  const app::DriveResult r = app::drive(spec, [&](const std::string& line) { lines.push_back(line); });
  EXPECT_NEAR(r.executed.travel_time(), 14.0, 0.05);
  EXPECT_TRUE(r.tracked.log.completed());
  EXPECT_EQ(r.executed.target_time, 14.0);
  ASSERT_GE(lines.size(), 2u);  // the first guess (W = 1) is not it
  EXPECT_EQ(lines.front().rfind("drive 1: W = 1.0000", 0), 0u) << lines.front();
  // The drive at the weight found is the drive the search returned.
  app::DriveSpec at = drive_spec("s-bend", planner::Objective::ms, r.executed.weight);
  EXPECT_NEAR(app::drive(at).executed.travel_time(), r.executed.travel_time(), 1e-9);
  spec.planner_cmd = "true";
  EXPECT_THROW(app::drive(spec), InputError);
}

// Re-planning from noisy positions must not feed the noise back: with the
// previous waypoint at the previous estimate, each plan read that estimate's
// error as a heading over a whole 13 m step, the car followed, and the next
// plan overshot the other way (jumps alternating in sign, growing 1.5x per
// re-plan, the car off the road within 5 s). From the car's own course: stable.
TEST(DriveLoop, PositionNoiseDoesNotGrowIntoAlternatingPlanJumps) {
  app::DriveSpec spec = drive_spec("a12-exit", planner::Objective::ms, 4.397);
  spec.plan.request.sampling_time = 0.5;
  spec.disturbances = {{"estimation", {{"position_noise", 0.02}}}};
  const app::DriveResult r = app::drive(spec);
  ASSERT_TRUE(r.tracked.log.completed()) << r.tracked.log.stop_text();
  EXPECT_LT(output::replan_statistics(r.replans)["plan_jump"]["offset_max_m"].get<double>(), 0.3);
  EXPECT_LT(r.tracked.report.max_lateral_error, 0.3);
}

// The run service states each spec rule once (app::validate, app::set_car); the
// CLI, sweep and Python tests meet the same rules through their front ends.
TEST(SpecRules, APlanNeedsExactlyOneOfAWeightAndATargetTime) {
  app::PlanSpec spec;
  spec.scenario = scenarios::parse_scenario_ref("urban-corner");
  EXPECT_THROW(app::validate(spec), InputError);  // neither
  spec.weight = 2.0, spec.request.target_time = 30.0;
  EXPECT_THROW(app::validate(spec), InputError);  // both
  EXPECT_THROW(app::plan(spec), InputError);      // plan() checks before solving
  spec.request.target_time.reset();
  EXPECT_NO_THROW(app::validate(spec));
  spec.search_start_weight = 3.0;  // where a target time's search starts: needs a target time
  EXPECT_THROW(app::validate(spec), InputError);
  spec.weight.reset(), spec.request.target_time = 30.0;
  EXPECT_NO_THROW(app::validate(spec));
  try {
    app::PlanSpec neither;
    neither.source = "here";
    app::validate(neither);
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "here");
    EXPECT_EQ(e.field(), "weight/target_time");
  }
}

TEST(SpecRules, ADriveWithAnExternalPlannerTakesNoTargetTime) {
  app::DriveSpec spec = drive_spec("urban-corner", planner::Objective::ms, 2.0);
  EXPECT_NO_THROW(app::validate(spec));
  spec.plan.weight.reset();
  EXPECT_THROW(app::validate(spec), InputError);  // calmride's planner: as a plan
  EXPECT_THROW(app::drive(spec), InputError);
  spec.planner_cmd = "true";
  EXPECT_NO_THROW(app::validate(spec));  // an external planner needs no weight
  spec.plan.request.target_time = 30.0;
  EXPECT_THROW(app::validate(spec), InputError);
}

TEST(SpecRules, TheCarThatDrivesIsTheOnePlannedFor) {
  vehicle::VehicleParams wide;
  wide.body_width = 2.6;
  app::DriveSpec drive;
  app::set_car(drive, wide);
  ASSERT_TRUE(drive.plan.vehicle.has_value());
  EXPECT_EQ(drive.plan.vehicle->body_width, 2.6);
  EXPECT_EQ(drive.track.vehicle.body_width, 2.6);
  app::RunSteps steps;
  steps.plan.emplace();
  app::set_car(steps, wide);  // nothing drives: the plan keeps the scenario's width
  EXPECT_FALSE(steps.plan->vehicle.has_value());
  steps.track.emplace();
  app::set_car(steps, wide);
  EXPECT_EQ(steps.plan->vehicle->body_width, 2.6);
  EXPECT_EQ(steps.track->vehicle.body_width, 2.6);
}
