#include "run_service.hpp"
#include "report.hpp"
#include "service_parts.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/scenarios/surface.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

namespace calmride::app {
namespace fs = std::filesystem;
using core::fixed;

void validate(const PlanSpec& spec) {
  const std::optional<double>& target = spec.request.target_time;
  if (spec.weight.has_value() == target.has_value())
    throw InputError(spec.source, "weight/target_time",
                     spec.weight ? number_text(*spec.weight) + "/" + number_text(*target) : "",
                     "give exactly one: a weight W on travel time or a target travel time T, s");
  if (spec.search_start_weight && !target)
    throw InputError(spec.source, "search_start_weight", number_text(*spec.search_start_weight),
                     "is where a target time's search starts; there is no target time");
}

void set_car(RunSteps& steps, const vehicle::VehicleParams& car) {
  if (steps.track) steps.track->vehicle = car;
  if (steps.plan && steps.track) steps.plan->vehicle = car;
}

void require_receding_mode(planner::PlanMode mode, bool receding_options_given, const std::string& source,
                           const std::string& problem) {
  if (mode == planner::PlanMode::integral && receding_options_given)
    throw InputError(source, "mode", "integral", problem);
}

planner::PlannerOptions planner_options(const PlanSpec& spec, const scenarios::Route& route) {
  planner::PlannerOptions options;
  options.objective = spec.objective;
  const scenarios::Scenario& scenario = route.scenario();
  if (!scenario.planner_overrides.is_null()) {
    planner::apply_options_json(scenario.planner_overrides, scenario.source + " (planner)", options);
    planner::check_end_conditions(options.end, route, scenario.source + " (planner)");
  }
  if (!spec.options_file.empty()) {
    planner::apply_options_json(read_json_file(spec.options_file), spec.options_file, options);
    planner::check_end_conditions(options.end, route, spec.options_file);
  }
  if (!spec.options.is_null()) {
    planner::apply_options_json(spec.options, spec.source + " (options)", options);
    planner::check_end_conditions(options.end, route, spec.source + " (options)");
  }
  if (spec.weight)
    options.weight = *spec.weight;
  else if (spec.search_start_weight)
    options.weight = *spec.search_start_weight;
  if (spec.solver) options.solver_choice = *spec.solver;
  planner::validate(options, spec.source);
  return options;
}

scenarios::Route route_for(const PlanSpec& spec) {
  scenarios::Scenario scenario = scenarios::load_scenario(spec.scenario);
  if (spec.vehicle) scenario.vehicle_width = spec.vehicle->body_width;
  return scenarios::Route(std::move(scenario));
}

std::string recorded_source(scenarios::ScenarioRef scenario) {
  if (!scenarios::is_builtin(scenario.name_or_path))
    scenario.name_or_path = fs::absolute(scenario.name_or_path).string();
  return scenarios::to_string(scenario);
}

namespace {

// A plan no car of `car`'s tyres drives, or a target time at the road's limits: said, not refused.
constexpr double kNearFastest = 1.05;  // of the fastest travel time the speed limits allow
std::vector<std::string> plan_warnings(const planner::Plan& plan, const scenarios::Route& route,
                                       const vehicle::VehicleParams& car) {
  std::vector<std::string> out;
  const double mu_g = car.max_lateral_acceleration(), peak = plan.metrics.peak_a;
  if (peak > mu_g)
    out.push_back("the planned peak acceleration " + fixed(peak, 2) + " m/s^2 is " + fixed(peak / mu_g, 2) +
                  " x what friction allows (mu g " + fixed(mu_g, 2) + " m/s^2): no car with these tyres drives it");
  double fastest = 0.0;  // s: every segment at its limit
  for (std::size_t k = 0; k + 1 < route.stations().size(); ++k)
    fastest += (route.stations()[k + 1].s - route.stations()[k].s) /
               std::min(route.stations()[k].v_max, route.stations()[k + 1].v_max);
  if (plan.target_time && plan.metrics.travel_time <= kNearFastest * fastest)
    out.push_back("the target time " + fixed(*plan.target_time, 2) + " s is within " +
                  fixed(100.0 * (kNearFastest - 1.0), 0) + " % of the fastest the speed limits allow (" +
                  fixed(fastest, 2) + " s, W = " + number_text(plan.weight) + ")");
  return out;
}

}  // namespace

planner::Plan plan(const PlanSpec& spec, const Progress& progress) {
  validate(spec);
  const scenarios::Route route = route_for(spec);
  const planner::PlannerOptions options = planner_options(spec, route);
  planner::PlanRequest request = spec.request;
  request.source = spec.source;
  const ChosenSolver solver(options.solver_choice);
  planner::Plan plan = planner::plan_route(route, options, request, solver.get(), progress);
  plan.scenario_source = recorded_source(spec.scenario);
  plan.warnings = plan_warnings(plan, route, spec.vehicle.value_or(vehicle::VehicleParams{}));
  return plan;
}

planner::DerivativeReport check_derivatives(const PlanSpec& spec) {
  validate(spec);
  const scenarios::Route route = route_for(spec);
  planner::PlanningProblem problem(planner::integral_setup(route, planner_options(spec, route)));
  return planner::check_derivatives(problem, problem.initial_guess(), Eigen::VectorXd::Ones(problem.num_constraints()));
}

void require_converged(const planner::Plan& plan) {
  if (!plan.solver.success)
    throw PlanningFailure("planning did not converge (" + plan.solver.status + ": " + plan.solver.message +
                          "); no plan written. --allow-suboptimal writes it anyway.");
}

scenarios::Route route_of(const planner::Plan& plan, const std::string& where) {
  if (plan.scenario_source.empty())
    throw InputError(where, "scenario_source", "", "needed to reload the route's lane bounds");
  const scenarios::ScenarioRef ref = scenarios::parse_scenario_ref(plan.scenario_source);
  if (!scenarios::is_builtin(ref.name_or_path) && !std::filesystem::exists(ref.name_or_path))
    throw InputError(where, "scenario_source", plan.scenario_source,
                     "names no built-in scenario and no file (was the scenario moved?)");
  return scenarios::Route(scenarios::load_scenario(ref));
}

PlanOnRoute load_plan(const output::RunDirectory& dir) {
  planner::Plan plan = dir.read_plan();
  scenarios::Route route = route_of(plan, dir.summary_json().string());
  return {std::move(plan), std::move(route)};
}

tracking::SimOptions simulation_on(const scenarios::Route& route) {
  tracking::SimOptions sim;
  if (!route.flat()) sim.surface = std::make_shared<const scenarios::RoadSurface>(route);
  return sim;
}

tracking::FeasibilityReport verdict(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec,
                                    const tracking::SimLog& log, tracking::LaneRule lane_rule) {
  tracking::FeasibilityReport report =
      tracking::analyse(plan, route, spec.vehicle, log, spec.thresholds, {}, lane_rule);
  if (spec.sickness) report.sickness = tracking::compare_sickness(plan, log, *spec.sickness, spec.sickness_laps);
  report.controller = spec.controller;
  report.model = spec.model;
  return report;
}

TrackResult track(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec,
                  tracking::LaneRule lane_rule) {
  TrackResult r;
  r.log = tracking::simulate(plan, spec.vehicle, spec.model, spec.controller, spec.gains, simulation_on(route));
  r.report = verdict(plan, route, spec, r.log, lane_rule);
  return r;
}

namespace {

// A lane through the trajectory's points, as lane.csv will hold them (the numbers
// rounded as the file writes them, so the run reloads the very same route). Its speed
// limit: the world's lane under each point; elsewhere (and without a world) 10 % + 1 m/s
// above the trajectory's top speed.
scenarios::LanePoints lane_of(const drives::Trajectory& tr, const scenarios::World* world, core::CsvTable& table) {
  const auto rounded = [](double v) { return std::stod(core::format_number(v)); };
  scenarios::LanePoints points;
  const double free = rounded(1.1 * *std::max_element(tr.v.begin(), tr.v.end()) + 1.0);
  const scenarios::MotionTrack states = drives::motion_track(tr);
  const scenarios::RoadLane* lane = nullptr;
  for (std::size_t i = 0; i < tr.x.size(); ++i) {
    points.x.push_back(rounded(tr.x[i])), points.y.push_back(rounded(tr.y[i])), points.rows.push_back(tr.lines[i]);
    if (world) lane = scenarios::lane_at(*world, {tr.x[i], tr.y[i]}, states.heading[i], lane);
    points.v_max_at.push_back(lane ? rounded(lane->v_max) : free);
    points.v_max = std::max(points.v_max.value_or(0.0), points.v_max_at.back());
    table.add_row({points.x.back(), points.y.back(), points.v_max_at.back()});
  }
  return points;
}

// A solution's benchmark id names its scenario ("KS2:SM1:DEU_Guetersloh-36_1_T-1:2020a"): judged in
// another scenario's world it would be judged against the wrong road users and goal.
void require_same_benchmark(const drives::Trajectory& tr, const scenarios::World& world) {
  const std::size_t a = tr.benchmark_id.find(':'), b = tr.benchmark_id.find(':', a + 1), c = tr.benchmark_id.rfind(':');
  if (world.benchmark_id.empty() || a == std::string::npos || b == std::string::npos || c <= b) return;
  const std::string solved = tr.benchmark_id.substr(b + 1, c - b - 1);
  if (solved != world.benchmark_id)
    throw InputError(tr.source, "CommonRoadSolution@benchmark_id", tr.benchmark_id,
                     "solves scenario " + solved + ", not " + world.source + "'s " + world.benchmark_id +
                         " (give its own scenario)");
}

// The trajectory file, in the steps of `time_step`, else the world's or the road's.
drives::Trajectory read_in(const std::string& file, std::optional<double> time_step, const scenarios::World* world,
                           const std::optional<scenarios::ScenarioRef>& scenario) {
  const std::optional<std::string> problem = scenario ? scenario->selection.planning_problem : std::nullopt;
  if (!time_step && world && world->time_step > 0.0) time_step = world->time_step;
  return drives::read_trajectory(file, time_step, problem);
}

}  // namespace

TrajectoryRun trajectory_run(const std::string& file, const std::optional<scenarios::ScenarioRef>& scenario,
                             const fs::path& lane_path, std::optional<double> time_step) {
  TrajectoryRun run;
  if (scenario) run.world = scenarios::load_world(*scenario);
  scenarios::Scenario road;
  std::string source;
  if (scenario && !run.world) {  // a road without a world: the trajectory on its lane
    road = scenarios::load_scenario(*scenario), source = recorded_source(*scenario);
    run.trajectory = read_in(file, time_step ? time_step : road.time_step, nullptr, scenario);
  } else {  // its own path; a world adds the speed limits under it (and is judged against, in track_trajectory)
    run.trajectory = read_in(file, time_step, run.world ? &*run.world : nullptr, scenario);
    if (run.world) require_same_benchmark(run.trajectory, *run.world);
    if (run.world && !scenario->selection.planning_problem && !run.trajectory.planning_problem.empty() &&
        run.trajectory.planning_problem != run.world->problem) {  // the problem the solution solves
      scenarios::ScenarioRef solved = *scenario;
      solved.selection.planning_problem = run.trajectory.planning_problem;
      run.world = scenarios::load_world(solved);
    }
    core::CsvTable table({"x", "y", "v_max"});
    source = fs::absolute(lane_path).string();
    road = scenarios::points_scenario(lane_of(run.trajectory, run.world ? &*run.world : nullptr, table), source);
    run.lane_csv = table.text();
  }
  run.route.emplace(std::move(road));
  run.on_route = drives::trajectory_plan(run.trajectory, *run.route, {});
  run.on_route.plan.scenario = run.route->scenario().name;
  run.on_route.plan.scenario_source = source;
  if (run.world) {
    scenarios::ScenarioRef judged_in = *scenario;
    judged_in.selection.planning_problem =
        run.world->problem.empty() ? std::nullopt : std::optional(run.world->problem);
    run.on_route.plan.world_source = recorded_source(judged_in);
    run.on_route.plan.world_t0 = run.trajectory.t.front();
  }
  return run;
}

namespace {

// The car with the benchmark vehicle's body (length, width; its wheel track narrowed to
// fit within the body, kBodyToTrack less).
constexpr double kBodyToTrack = 0.2;  // m
vehicle::VehicleParams with_body(vehicle::VehicleParams car, const scenarios::Footprint& body) {
  car.body_length = body.length, car.body_width = body.width;
  car.track_width = std::min(car.track_width, body.width - kBodyToTrack);
  return car;
}

}  // namespace

TrajectoryRun track_trajectory(const std::string& file, const std::optional<scenarios::ScenarioRef>& scenario,
                               const fs::path& lane_path, const TrackSpec& spec, std::optional<double> time_step) {
  TrajectoryRun run = trajectory_run(file, scenario, lane_path, time_step);
  run.car = spec.vehicle;
  if (!run.world) {
    run.tracked = track(run.on_route.plan, *run.route, spec);
    return run;
  }
  const std::optional<int> set = drives::vehicle_set(run.trajectory.benchmark_id);
  const scenarios::Footprint planned_box =
      set ? drives::benchmark_footprint(*set, run.trajectory.source) : tracking::body_footprint(spec.vehicle);
  TrackSpec driven = spec;
  if (set && !spec.vehicle_given) run.car = driven.vehicle = with_body(spec.vehicle, planned_box);
  run.tracked = track(run.on_route.plan, *run.route, driven, tracking::LaneRule::world_road);
  const tracking::WorldMotion motion{&*run.world, drives::motion_track(run.trajectory), planned_box,
                                     run.trajectory.t.front()};
  tracking::judge_world(run.tracked.report, motion, run.tracked.log, run.car, spec.thresholds);
  return run;
}

void write_trajectory_run(const output::RunDirectory& dir, const TrajectoryRun& run) {
  const nlohmann::json check = drives::to_json(run.on_route.check, run.trajectory);
  dir.write_trajectory_run({run.lane_csv, run.on_route.plan, check, run.tracked.log, run.tracked.report, run.car});
}

RunOutcome run(const RunSteps& steps, const output::RunDirectory& dir, const Progress& progress,
               const std::function<void(int, int)>& frame_progress) {
  if (steps.plan) validate(*steps.plan);
  output::check_output_directory(dir.path());
  RunOutcome outcome;
  if (steps.plan) {
    planner::Plan p = plan(*steps.plan, progress);
    require_converged(p);
    dir.write_plan(p);
    outcome.plan = std::move(p);
  }
  if (steps.track) {
    const PlanOnRoute p = load_plan(dir);
    outcome.tracked = track(p.plan, p.route, *steps.track);
    dir.write_tracking(outcome.tracked->log, outcome.tracked->report, steps.track->vehicle);
  }
  if (steps.figure || steps.video) {  // drawn from the files, as `calmride plot` and `render` draw them
    const render::RunData data = render::load_run(dir.path());
    if (steps.figure) {
      outcome.figure = dir.path() / "figure_motion.png";
      render::write_figure({data}, *outcome.figure);
    }
    if (steps.video) outcome.video = render::render_video(data, *steps.video, frame_progress);
  }
  return outcome;
}

std::vector<drives::TruthSample> truth_of(const tracking::SimLog& log) {
  std::vector<drives::TruthSample> truth;
  for (const tracking::LogRow& r : log.rows) truth.push_back({r.t, r.x, r.y, r.heading, r.v, r.ax, r.ay});
  return truth;
}

std::string brief_report(const planner::Plan& plan, const output::RunDirectory& dir) {
  const planner::ComfortMetrics& m = plan.metrics;
  const bool solved = plan.mode != planner::PlanOrigin::external;  // an external plan had no solver of ours
  std::string s =
      "plan          " + plan.scenario + ", objective " + planner::to_string(plan.objective) + ", mode " +
      planner::to_string(plan.mode) + "\n" + "solver        " +
      (!solved ? std::string("none: an external plan, scored as given")
               : (plan.solver.name.empty() ? "" : plan.solver.name + ": ") + plan.solver.status + ", " +
                     std::to_string(plan.receding ? plan.receding->iterations_total : plan.solver.iterations) +
                     " iterations, " + fixed(plan.solver.solve_time_s, 3) + " s over " +
                     std::to_string(plan.solver.solves) + " solve(s)") +
      "\n" + "weight W      " + number_text(plan.weight) + "\n";
  if (plan.receding) {
    const planner::RecedingReport& r = *plan.receding;
    s += "receding      Tp " + number_text(r.preview_time) + " s, Ts " + number_text(r.sampling_time) + " s, Np " +
         std::to_string(r.horizon) + ": " + std::to_string(r.steps) + " steps, " + std::to_string(r.fallbacks) +
         " fallbacks" +
         (r.solver_fallbacks ? " (" + std::to_string(r.solver_fallbacks) + " steps solved by Ipopt)" : std::string()) +
         ", step solve median " + fixed(r.step_ms_median, 2) + " ms, p99 " + fixed(r.step_ms_p99, 2) + " ms, max " +
         fixed(r.step_ms_max, 2) + " ms, real-time margin Ts/p99 " + fixed(r.realtime_margin(), 1) + "\n";
  }
  s += "travel time   " + fixed(m.travel_time, 2) + " s\n" + "D_MS          " + fixed(m.d_ms, 3) + " m^2/s^3 (motion " +
       fixed(m.d_ms_motion, 3) + ", tail " + fixed(m.d_ms_tail, 3) + "), MSDV " + fixed(m.msdv, 3) + " m/s^1.5\n" +
       "D_MA          " + fixed(m.d_ma, 3) + " m^2/s^3\n" + "MSDV ISO Wf   " + fixed(m.msdv_iso_wf, 3) + " m/s^1.5\n" +
       "peak accel.   ax " + fixed(m.peak_ax, 2) + ", ay " + fixed(m.peak_ay, 2) + ", combined " + fixed(m.peak_a, 2) +
       " m/s^2\n";
  for (const std::string& w : plan.warnings) s += "warning       " + w + "\n";
  s += "written       " + dir.plan_csv().string() + ", " + dir.summary_json().string() + "\n";
  return s;
}

namespace {

std::string users_text(const scenarios::RoadUserFigures& u) {
  if (u.collision) return "collides with " + u.collision->user + " at t = " + fixed(u.collision->t, 2) + " s";
  std::string s = "min distance " + (u.min_distance ? fixed(*u.min_distance, 2) + " m" : std::string("-"));
  s += ", min TTC " + (u.min_ttc ? fixed(*u.min_ttc, 2) + " s (" + u.min_ttc_user + ")" : std::string("-"));
  if (u.min_headway) s += ", min headway " + fixed(*u.min_headway, 2) + " s (" + u.min_headway_user + ")";
  return s;
}

std::string goal_text(const std::optional<scenarios::GoalFigures>& g) {
  if (!g) return "-";
  return g->reached ? "reached at t = " + fixed(*g->t, 2) + " s" : "missed";
}

// The world checks, a line each: road users, road, goal, start.
std::string world_report(const tracking::WorldVerdict& w) {
  const std::optional<scenarios::MotionFigures>& car = w.achieved;
  std::string lanes;
  for (const std::string& id : w.planned.road.lanes) lanes += (lanes.empty() ? "" : ", ") + id;
  std::string s = "road users    " + std::to_string(w.road_users) + ": planned " + users_text(w.planned.users) +
                  (car ? "; car " + users_text(car->users) : "") + "\n";
  s += "road          lanes " + (lanes.empty() ? std::string("none") : lanes) + "; " +
       std::to_string(w.planned.road.lane_changes) +
       (w.planned.road.lane_changes == 1 ? " lane change" : " lane changes") + "; outside it: planned " +
       fixed(w.planned.road.outside_s, 2) + " s" + (car ? ", car " + fixed(car->road.outside_s, 2) + " s" : "") + "\n";
  if (w.planned.goal)
    s += "goal          planned " + goal_text(w.planned.goal) + (car ? ", car " + goal_text(car->goal) : "") + "\n";
  if (w.start)
    s += "start         " + std::string(w.start->matches ? "matches" : "does not match") +
         " the planning problem's initial state (" + fixed(w.start->position_error, 2) + " m, " +
         fixed(w.start->orientation_error, 3) + " rad, " + fixed(w.start->velocity_error, 2) + " m/s off)\n";
  return s;
}

}  // namespace

std::string brief_report(const TrackResult& result, const output::RunDirectory& dir) {
  const tracking::SimLog& log = result.log;
  const tracking::FeasibilityReport& report = result.report;
  const std::string controller = report.controller ? tracking::to_string(*report.controller) : "a controller";
  const std::string model = report.model ? vehicle::to_string(*report.model) : "?";
  std::string s = "tracked       " + controller + " on the " + model + " model: " + log.stop_text() +
                  " at t = " + fixed(log.stop_time, 2) + " s (" +
                  fixed(log.stop_time / std::max(log.wall_time_s, 1e-9), 0) + "x real time)\n" +
                  "errors        lateral RMS " + fixed(report.rms_lateral_error, 3) + " m, max " +
                  fixed(report.max_lateral_error, 3) + " m; speed RMS " + fixed(report.rms_speed_error, 3) +
                  " m/s; heading RMS " + fixed(report.rms_heading_error, 4) + " rad\n" + "comfort       D_MS planned " +
                  fixed(report.d_ms.planned, 2) + ", achieved " + fixed(report.d_ms.achieved, 2) + "; D_MA planned " +
                  fixed(report.d_ma.planned, 2) + ", achieved " + fixed(report.d_ma.achieved, 2) + "\n" +
                  "verdict       " + (report.feasible ? "feasible" : "infeasible") + "\n";
  if (const auto& m = report.sickness)
    s += "sickness      MSI (" + std::string(planner::to_string(m->options.model)) + ") after the drive planned " +
         fixed(m->msi_drive.planned, 3) + " %, achieved " + fixed(m->msi_drive.achieved, 3) + " %; after " +
         std::to_string(m->laps) + " laps planned " + fixed(m->msi_laps.planned, 2) + " %, achieved " +
         fixed(m->msi_laps.achieved, 2) + " %\n";
  for (const std::string& reason : report.reasons) s += "              - " + reason + "\n";
  if (report.world) s += world_report(*report.world);
  for (const std::string& warning : report.warnings) s += "warning       " + warning + "\n";
  s += "written       " + dir.achieved_csv().string() + ", " + dir.wheels_csv().string() + ", " +
       dir.feasibility_json().string() + ", " + dir.vehicle_json().string() + "\n";
  return s;
}

std::string brief_report(const render::VideoStats& stats, const render::VideoOptions& o) {
  std::string s = "rendered      " + std::to_string(stats.frames) + (stats.frames == 1 ? " frame " : " frames ") +
                  std::to_string(o.width) + "x" + std::to_string(o.height) + " in " + fixed(stats.total_s, 1) + " s (" +
                  fixed(stats.frames / stats.total_s, 1) + " fps, " + render::to_string(stats.backend) + "; scene " +
                  fixed(stats.scene_s, 1) + " s, overlay " + fixed(stats.overlay_s, 1) + " s, handing to the encoder " +
                  fixed(stats.encode_s, 1) + " s)\n";
  if (!o.mp4.empty()) s += "written       " + o.mp4.string() + "\n";
  if (!o.frames_dir.empty()) s += "written       " + o.frames_dir.string() + "/frame_*.png\n";
  return s;
}

std::filesystem::path plot(const std::filesystem::path& run_dir, const std::vector<std::filesystem::path>& compare,
                           const std::string& format, const std::filesystem::path& out) {
  if (format != "png" && format != "svg" && format != "pdf")
    throw InputError("plot request", "format", format, "expected png, svg or pdf");
  std::vector<std::filesystem::path> seen{std::filesystem::weakly_canonical(run_dir)};
  for (const std::filesystem::path& dir : compare) {
    if (std::find(seen.begin(), seen.end(), std::filesystem::weakly_canonical(dir)) != seen.end())
      throw InputError("plot request", "compare", dir.string(),
                       "is already in the figure (a run compared with itself)");
    seen.push_back(std::filesystem::weakly_canonical(dir));
  }
  std::vector<render::RunData> runs{render::load_run(run_dir)};
  for (const std::filesystem::path& dir : compare) runs.push_back(render::load_run(dir));
  const std::filesystem::path dir = out.empty() ? run_dir : out;
  output::prepare_directory(dir);
  const std::filesystem::path file = dir / ((compare.empty() ? "figure_motion." : "figure_compare.") + format);
  render::write_figure(runs, file);
  return file;
}

Evaluation evaluate(const std::filesystem::path& log_file, const std::string& scenario,
                    const std::filesystem::path& out, const std::filesystem::path& compare) {
  const scenarios::Route route(scenarios::load_scenario(scenario));
  const drives::DriveLog log = drives::read_drive_log(log_file.string(), route);
  Evaluation e{drives::reconstruct(log, route), {}, route.scenario().name};
  const drives::Reconstruction& r = e.reconstruction;
  output::check_output_directory(out);
  e.summary = drives::summary_json(r, route.scenario().name, log_file.string());
  // Every file or none: the figures are drawn (and the comparison reads, and can reject,
  // the sweep directory) before anything is written.
  output::FileSet files;
  if (!compare.empty())
    e.summary["planners"] = sweep::compare_drive(compare, r.t_end - r.t_start, r.metrics.d_ms, r.metrics.d_ma,
                                                 out / "figure_compare.png", files);
  files.add(out / "figure_fusion.png", render::fusion_figure(log, r, out / "figure_fusion.png"));
  files.add(out / "reconstructed.csv", drives::reconstruction_table(r).text());
  files.add_json(out / "summary.json", e.summary);
  files.commit();
  return e;
}

}  // namespace calmride::app
