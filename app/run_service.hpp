#pragma once
// The run service: plan -> track -> figure -> video, the one pipeline that the
// commands plan, track, run, sweep and tune (and the Python API) call, so that
// the same inputs give the same results whichever way they arrive.
#include "calmride/drives/drive_log.hpp"
#include "calmride/drives/trajectory.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/derivative_check.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/render/video.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/tracking/disturbances.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

namespace calmride::app {

using Progress = std::function<void(const std::string&)>;

// A plan that cannot be used (the solver did not converge, an external planner
// failed the drive): exit code 1.
struct PlanningFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PlanSpec {
  scenarios::ScenarioRef scenario{scenarios::default_scenario_name, {}};  // built-in name or file, road selection
  planner::Objective objective = planner::Objective::ms;
  planner::PlanRequest request;                 // mode, Tp/Ts, warm start, target time
  std::optional<double> weight;                 // W on travel time; exactly one of this and request.target_time
  std::optional<double> search_start_weight;    // with a target time: the W its search starts from (else the options')
  std::optional<planner::SolverChoice> solver;  // overrides the options' solver.name
  std::string options_file;                     // planner options JSON, applied over the scenario's "planner" object
  nlohmann::json options;  // planner options as an object (the Python API's), applied after the file
  // The car to plan for: its body width sets the lateral bounds (else the scenario's vehicle_width).
  std::optional<vehicle::VehicleParams> vehicle;
  std::string source = "plan request";  // names the origin of these fields (and of request's) in messages
};

// The rules of the specs, checked in this one place: plan(), check_derivatives(),
// run() and drive() call them, so the CLI, sweeps and Python meet the same rules with
// the same messages (InputError naming the spec's source and field). A plan needs
// exactly one of a weight and a target time.
void validate(const PlanSpec& spec);
// Receding-horizon options given for an integral plan are an error (`problem` says
// which, in the caller's words), not ignored: the CLI's and Python's one rule.
void require_receding_mode(planner::PlanMode mode, bool receding_options_given, const std::string& source,
                           const std::string& problem);

// The planner options a spec means: defaults, then the scenario's "planner"
// object, then the options file, then the objective and weight.
planner::PlannerOptions planner_options(const PlanSpec& spec, const scenarios::Route& route);

// Loads the scenario and plans. The plan's solver report says whether it
// converged; it carries its scenario source so its route can be reloaded.
planner::Plan plan(const PlanSpec& spec, const Progress& progress = {});
// The planning problem's derivatives against finite differences, at the initial
// guess of the spec's whole-route problem with unit multipliers (plan --check-derivatives).
planner::DerivativeReport check_derivatives(const PlanSpec& spec);
// Throws PlanningFailure unless the plan converged.
void require_converged(const planner::Plan& plan);

// The route a plan was made on; `where` names the plan in messages.
scenarios::Route route_of(const planner::Plan& plan, const std::string& where);

// A run directory's plan and the route it was made on.
struct PlanOnRoute {
  planner::Plan plan;
  scenarios::Route route;
};
PlanOnRoute load_plan(const output::RunDirectory& dir);

struct TrackSpec {
  tracking::Controller controller = tracking::Controller::stanley;
  vehicle::Model model = vehicle::Model::tire;
  vehicle::VehicleParams vehicle;
  tracking::Gains gains;
  tracking::FeasibilityThresholds thresholds;
  // Predicted sickness, planned vs achieved, after the drive and after `sickness_laps` laps (off: nullopt).
  std::optional<planner::SicknessOptions> sickness = planner::SicknessOptions{};
  int sickness_laps = 30;
  // `vehicle` came from the user (--vehicle): a benchmark solution's vehicle set does not resize its body.
  bool vehicle_given = false;
};

struct TrackResult {
  tracking::SimLog log;
  tracking::FeasibilityReport report;
};
// With LaneRule::world_road the route's lane edges are not judged (a world's road is, by judge_world).
TrackResult track(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec,
                  tracking::LaneRule lane_rule = tracking::LaneRule::route_lane);

// calmride track --trajectory: another planner's trajectory file on the scenario's
// lane as a plan (drives::trajectory_plan), recording the scenario so the run
// reloads its route, and tracked as `track` tracks a plan.
struct TrajectoryRun {
  drives::Trajectory trajectory;
  drives::TrajectoryPlan on_route;
  TrackResult tracked;
  std::string lane_csv;                   // without a scenario: the lane built from the trajectory, for `lane_path`
  std::optional<scenarios::Route> route;  // the plan's
  std::optional<scenarios::World> world;  // a CommonRoad scenario's: judged against (road users, road, goal, start)
  vehicle::VehicleParams car;             // the car driven (vehicle.json)
};
// The trajectory file as a plan on the scenario's route, recording the scenario; without
// one, on a lane through the trajectory's own points (scenarios::points_scenario, its
// speed limit 10 % + 1 m/s above the trajectory's top speed), recorded as `lane_path`,
// where the caller writes lane_csv.
// A CommonRoad solution's steps are `time_step` s long, else the scenario's (CommonRoad) time step.
// A CommonRoad scenario is a world (scenarios::load_world): the trajectory then drives its own
// path, with the speed limits of the lanelets under it, and is judged against the world. A
// solution's benchmark vehicle (its id's set) gives the car driven its body, unless spec.vehicle_given.
TrajectoryRun trajectory_run(const std::string& file, const std::optional<scenarios::ScenarioRef>& scenario,
                             const std::filesystem::path& lane_path = {}, std::optional<double> time_step = {});
TrajectoryRun track_trajectory(const std::string& file, const std::optional<scenarios::ScenarioRef>& scenario,
                               const std::filesystem::path& lane_path, const TrackSpec& spec,
                               std::optional<double> time_step = {});
// lane.csv (when it drove its own), the plan, trajectory.json and the tracking files, as one unit.
void write_trajectory_run(const output::RunDirectory& dir, const TrajectoryRun& run);

// calmride drive: the receding-horizon planner in the loop. Every step
// re-plans from the car's state (its position projected on the lane centre,
// its speed, the band-pass states advanced with its measured accelerations)
// and the controller follows the newest plan (docs/TRACKING.md).
// With planner_cmd, the planner is that command, spoken to over the JSON-lines
// protocol of docs/PROTOCOL.md, every replan_period.
struct DriveSpec {
  PlanSpec plan;             // scenario, objective, weight, Tp/Ts (request), solver, options
  TrackSpec track;           // the car, its model and controller
  double deadline_ms = 0.0;  // a slower solve (answer) is not used; 0: Ts (the replan period)
  // Disturbances (docs/TRACKING.md): the scenario's "disturbances" block, then
  // the file's keys over it, then the object's (none by default).
  std::string disturbances_file;
  nlohmann::json disturbances;
  std::uint64_t seed = 1;         // of the estimation noise
  std::string planner_cmd;        // an external planner's command line (/bin/sh -c); empty: calmride's RH planner
  double replan_period = 0.2;     // s, external planner
  double preview_s = 8.0;         // s at v_max of stations sent ahead, external planner
  int max_misses = 10;            // consecutive unusable answers that stop the drive (PlanningFailure)
  double start_timeout_s = 10.0;  // for the planner's answer to start, and to the first plan
  bool keep_plans = false;        // every plan followed into DriveResult::plans (and plans/)
};

struct DriveResult {
  planner::Plan executed;  // the waypoints driven from each plan (plan.csv)
  TrackResult tracked;     // the whole drive's log and verdict
  std::vector<planner::ReplanRecord> replans;
  vehicle::VehicleParams vehicle;    // the car as driven (actuator overrides applied; vehicle.json)
  std::vector<planner::Plan> plans;  // with keep_plans: every plan the car followed, in order (absolute times)
  double deadline_ms = 0.0;          // the deadline the drive applied
};
// The deadline within [0, 1e9] ms; calmride's planner in the loop: as validate(PlanSpec); an external
// planner: no target time, and its re-plan period, preview, start timeout and misses within their ranges.
void validate(const DriveSpec& spec);
DriveResult drive(const DriveSpec& spec, const Progress& progress = {});
// The car that drives is the one planned for: sets the track's car and plans for its body width.
void set_car(DriveSpec& spec, const vehicle::VehicleParams& car);
// The disturbances a drive on `route` meets; InputError naming the block, file or field.
tracking::Disturbances disturbances_for(const DriveSpec& spec, const scenarios::Route& route);
// plan.csv, summary.json (with the re-plan statistics under "drive"), achieved.csv,
// wheels.csv, feasibility.json, vehicle.json, replans.csv, and plans/ when kept.
void write_drive(const output::RunDirectory& dir, const DriveResult& result);

// Whole steps on run directories.
struct RunSteps {
  std::optional<PlanSpec> plan;               // plan into the directory (else it must hold a plan)
  std::optional<TrackSpec> track;             // then track it (the plan as written, like `calmride track`)
  bool figure = false;                        // then figure_motion.png
  std::optional<render::VideoOptions> video;  // then video (mp4 / frames as the options say)
};
struct RunOutcome {
  std::optional<planner::Plan> plan;
  std::optional<TrackResult> tracked;
  std::optional<std::filesystem::path> figure;
  std::optional<render::VideoStats> video;
};
// The car that drives (with a track step) is the one planned for, as set_car(DriveSpec&).
void set_car(RunSteps& steps, const vehicle::VehicleParams& car);
// Progress lines go to `progress`; `frame_progress` receives rendered frames.
RunOutcome run(const RunSteps& steps, const output::RunDirectory& dir, const Progress& progress = {},
               const std::function<void(int, int)>& frame_progress = {});

// The simulated drive as the truth a synthetic human-drive log is made from.
std::vector<drives::TruthSample> truth_of(const tracking::SimLog& log);

// The figure of a run (with others side by side) into `out` (default: the run's
// directory), format png, svg or pdf: figure_motion.* alone, figure_compare.* with others.
std::filesystem::path plot(const std::filesystem::path& run_dir, const std::vector<std::filesystem::path>& compare,
                           const std::string& format, const std::filesystem::path& out = {});

// A human drive's log reconstructed on its scenario and scored, written to `out`
// (reconstructed.csv, summary.json, figure_fusion.png; figure_compare.png with a sweep to compare with).
struct Evaluation {
  drives::Reconstruction reconstruction;
  nlohmann::json summary;  // as written to summary.json
  std::string scenario;
};
Evaluation evaluate(const std::filesystem::path& log_file, const std::string& scenario,
                    const std::filesystem::path& out, const std::filesystem::path& compare = {});

// Brief reports for people, one line per aspect (CLI output).
std::string brief_report(const planner::Plan& plan, const output::RunDirectory& dir);
std::string brief_report(const TrackResult& result, const output::RunDirectory& dir);
std::string brief_report(const render::VideoStats& stats, const render::VideoOptions& options);
std::string brief_report(const DriveResult& result);

}  // namespace calmride::app
