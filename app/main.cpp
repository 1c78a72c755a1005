// calmride: the command-line program. Parses arguments, calls the run service
// and the libraries, prints their reports, and maps errors to exit codes
// (0 success, 2 bad input or usage, 1 internal failure).
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/drives/drive_log.hpp"
#include "calmride/output/files.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/render/video.hpp"
#include "calmride/scenarios/opendrive.hpp"
#include "calmride/scenarios/route.hpp"
#include "report.hpp"
#include "run_service.hpp"
#include "sickness.hpp"
#include "sweep.hpp"
#include "tune.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>
#include <unistd.h>

namespace {

using namespace calmride;
namespace fs = std::filesystem;
using core::fixed;

constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;
const std::string kCommandLine = "command line";  // the source of values given as flags

// A flag's number: finite and above zero (or at least zero). CLI11's own range
// checks print the limit as a 309-digit number.
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool ok = end != text.c_str() && *end == '\0' && std::isfinite(v) && (allow_zero ? v >= 0.0 : v > 0.0);
        return ok ? "" : "expected a " + std::string(allow_zero ? "non-negative" : "positive") + " number, got " + text;
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}
const CLI::Validator kPositive = number_check(false), kNonNegative = number_check(true);

// A flag's allowed values: the names of an enum's one name table.
template <class E, std::size_t N>
CLI::IsMember one_of(const std::array<core::EnumName<E>, N>& names) {
  std::vector<std::string> choices;
  for (const core::EnumName<E>& n : names) choices.emplace_back(n.name);
  return CLI::IsMember(choices);
}

struct Common {
  bool quiet = false;
  bool force_progress = false;  // --progress: progress lines on a non-terminal stderr too
  bool terminal() const { return ::isatty(STDERR_FILENO); }
  bool show_progress() const { return !quiet && (force_progress || terminal()); }
  // Off a terminal, at most one progress line per second (the last one always).
  bool due(bool last) const {
    if (!show_progress()) return false;
    if (terminal() || last) return true;
    const auto now = std::chrono::steady_clock::now();
    if (printed_once && now - last_line < std::chrono::seconds(1)) return false;
    printed_once = true, last_line = now;
    return true;
  }
  app::Progress lines() const {
    return [this](const std::string& line) {
      if (due(false)) std::cerr << "calmride: " << line << "\n";
    };
  }
  app::Progress status_line() const {  // one line rewritten in place (on a terminal)
    return [this](const std::string& line) {
      if (!due(false)) return;
      if (terminal())
        std::cerr << "\rcalmride: " << line << "      " << std::flush;
      else
        std::cerr << "calmride: " << line << "\n";
    };
  }
  void end_status_line() const {
    if (show_progress() && terminal()) std::cerr << "\n";
  }

 private:
  mutable bool printed_once = false;
  mutable std::chrono::steady_clock::time_point last_line;
};

// --scenario with the OpenDRIVE road selection (--road, --lane)
// and the CommonRoad one (--lanelet, --planning-problem), as one scenario reference.
struct ScenarioArgs {
  std::string scenario = scenarios::default_scenario_name;
  std::string roads, lanelets;
  std::optional<int> lane;
  std::optional<std::string> planning_problem;
  std::optional<double> centre_band;
  scenarios::ScenarioRef ref() const {
    scenarios::ScenarioRef r = scenarios::parse_scenario_ref(scenario);
    if (!roads.empty()) r.selection.roads = scenarios::parse_road_ids(roads, kCommandLine);
    if (lane) r.selection.lane = scenarios::checked_lane_id(*lane, kCommandLine);
    if (!lanelets.empty()) r.selection.lanelets = scenarios::parse_road_ids(lanelets, kCommandLine, "--lanelet");
    if (planning_problem) r.selection.planning_problem = *planning_problem;
    if (centre_band) r.selection.centre_band = scenarios::checked_centre_band(*centre_band, kCommandLine);
    return r;
  }
};

void add_scenario_options(CLI::App& cmd, ScenarioArgs& args, const std::string& what = "the route") {
  cmd.add_option("--scenario", args.scenario,
                 what +
                     ": a built-in scenario name, a scenario JSON file, an OpenDRIVE file (.xodr), a CommonRoad "
                     "scenario (.xml) or a lane CSV (x,y)")
      ->capture_default_str();
  cmd.add_option(
      "--road", args.roads,
      "OpenDRIVE: the roads to follow, ID[,ID...] (default: the first road, then its successors while unambiguous)");
  cmd.add_option("--lane", args.lane, "OpenDRIVE: the lane id to drive (default: the first right-hand driving lane)");
  cmd.add_option("--lanelet", args.lanelets,
                 "CommonRoad: the lanelets to follow, ID[,ID...], each a successor of the one before (default: from "
                 "the planning problem)");
  cmd.add_option("--planning-problem", args.planning_problem,
                 "CommonRoad: the planning problem whose initial state starts the route and whose goal it drives "
                 "to through successors (default: the file's first)");
  cmd.add_option("--centre-band", args.centre_band,
                 "CommonRoad: m the route may leave the lanelets' centre points, the smoothest line within it "
                 "(default 0.03; wider is smoother where the points are coarse)");
}

// --- plan ------------------------------------------------------------------

struct PlanArgs {
  ScenarioArgs scenario;
  std::string objective = "ms";
  std::string mode = "integral";
  std::optional<double> weight, target_time;
  double preview_time = 5.0, sampling_time = 0.2;  // --tp, --ts (mode rh)
  bool cold_start = false;                         // --no-warm-start (mode rh)
  std::string solver;                              // --solver, empty: the options' (default calmride)
  std::string options_file, vehicle_file;
  std::string out;
  bool allow_suboptimal = false;
  bool check_derivatives = false;

  app::PlanSpec spec() const {
    app::PlanSpec s;
    s.scenario = scenario.ref();
    s.objective = planner::parse_objective(objective, kCommandLine);
    s.weight = weight;
    s.options_file = options_file;
    if (!vehicle_file.empty()) s.vehicle = vehicle::read_vehicle_params(vehicle_file);
    s.request.mode = core::parse_enum(planner::plan_mode_names, mode, kCommandLine, "mode");
    s.request.preview_time = preview_time, s.request.sampling_time = sampling_time;
    s.request.warm_start = !cold_start;
    s.request.target_time = target_time;
    if (!solver.empty()) s.solver = planner::parse_solver_choice(solver, kCommandLine);
    s.source = kCommandLine;
    return s;
  }
};

void add_plan_options(CLI::App& cmd, PlanArgs& args) {
  add_scenario_options(cmd, args.scenario);
  cmd.add_option("--objective", args.objective, "ms (frequency-weighted, motion sickness) or ma (plain acceleration)")
      ->check(CLI::IsMember({"ms", "ma"}))
      ->capture_default_str();
  cmd.add_option("--mode", args.mode, "integral (one NLP over the whole route) or rh (receding horizon)")
      ->check(one_of(planner::plan_mode_names))
      ->capture_default_str();
  cmd.add_option("--tp", args.preview_time, "rh: preview time Tp, s (preview distance v Tp)")->capture_default_str();
  cmd.add_option("--ts", args.sampling_time, "rh: nominal sampling time Ts, s (Np = Tp / Ts intervals)")
      ->capture_default_str();
  cmd.add_flag("--no-warm-start", args.cold_start,
               "rh: start every step from the heuristic guess instead of the shifted previous plan");
  auto* weight = cmd.add_option("--weight", args.weight, "weight W on travel time in J = D + W T")->check(kPositive);
  auto* target = cmd.add_option("--target-time", args.target_time, "search W so the plan takes this travel time, s")
                     ->check(kPositive);
  weight->excludes(target);
  cmd.add_option("--solver", args.solver,
                 "NLP solver: calmride (default: the structured interior-point solver, falling back to Ipopt on a "
                 "failed solve) or ipopt (the reference)")
      ->check(one_of(planner::solver_choice_names));
  cmd.add_option("--options", args.options_file,
                 "planner options JSON (comfort filters, tail, solver, drivability limits; docs/PLANNER.md)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--vehicle", args.vehicle_file,
                 "vehicle parameters JSON: plan for its body width (default: the scenario's vehicle_width)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--out", args.out, "run directory for plan.csv and summary.json")->required();
  cmd.add_flag("--allow-suboptimal", args.allow_suboptimal, "write the plan even if the solver did not converge");
  cmd.add_flag("--check-derivatives", args.check_derivatives,
               "debug: first check the NLP's gradient, Jacobian and Hessian against finite differences and print the "
               "worst errors");
}

void plan_command(const PlanArgs& args, const Common& common) {
  const app::PlanSpec spec = args.spec();
  app::validate(spec);  // before the output directory is touched
  const output::RunDirectory dir(args.out);
  output::check_output_directory(dir.path());
  if (args.check_derivatives) std::cout << "derivatives   " << app::check_derivatives(spec).brief_report() << "\n";
  const planner::Plan plan = app::plan(spec, common.lines());
  if (!args.allow_suboptimal) app::require_converged(plan);
  dir.write_plan(plan);
  std::cout << app::brief_report(plan, dir);
}

// --- track -----------------------------------------------------------------

struct TrackArgs {
  std::string plan_dir, out, trajectory;
  std::optional<double> time_step;          // s per step of a CommonRoad solution
  ScenarioArgs road;                        // with --trajectory: the road it drives on
  const CLI::Option* road_given = nullptr;  // --scenario
  std::string controller = "stanley", model = "tire";
  std::string vehicle_file, gains_file, thresholds_file;

  app::TrackSpec spec() const {
    app::TrackSpec s;
    s.controller = tracking::parse_controller(controller, kCommandLine);
    s.model = vehicle::parse_model(model, kCommandLine);
    if (!vehicle_file.empty()) s.vehicle = vehicle::read_vehicle_params(vehicle_file), s.vehicle_given = true;
    if (!gains_file.empty()) s.gains = tracking::read_gains(gains_file);
    if (!thresholds_file.empty()) s.thresholds = tracking::read_thresholds(thresholds_file);
    return s;
  }
};

void add_track_options(CLI::App& cmd, TrackArgs& args, bool standalone) {
  if (standalone) {
    auto* plan = cmd.add_option("--plan", args.plan_dir, "run directory holding plan.csv and summary.json");
    cmd.add_option(
           "--trajectory", args.trajectory,
           "instead of a plan, another planner's trajectory: a CSV with t,x,y (v, heading, ax, ay optional) or a "
           "CommonRoad solution, driven on its own path and judged in a CommonRoad or OpenDRIVE --scenario's world "
           "(road users, road, goal, start: docs/VALIDATION.md), or on another --scenario's lane; needs --out")
        ->check(CLI::ExistingFile)
        ->excludes(plan);
    add_scenario_options(
        cmd, args.road,
        "with --trajectory (only): the world it is judged in (CommonRoad, OpenDRIVE) or the lane it is projected on "
        "(built-in, JSON, lane CSV; default: a lane through its points, DIR/lane.csv)");
    cmd.add_option("--time-step", args.time_step,
                   "with a CommonRoad solution, s per time step (default: a CommonRoad --scenario's timeStepSize)")
        ->check(kPositive);
    for (const char* name :
         {"--scenario", "--road", "--lane", "--lanelet", "--planning-problem", "--centre-band", "--time-step"})
      cmd.get_option(name)->excludes(plan);
    args.road_given = cmd.get_option("--scenario")->default_str("");
    cmd.add_option("--out", args.out,
                   "directory for achieved.csv, wheels.csv, feasibility.json, vehicle.json (default: --plan); "
                   "elsewhere it also gets a copy of the plan, so render and plot take it; with --trajectory "
                   "also plan.csv, summary.json and trajectory.json (what the projection found)");
  }
  cmd.add_option("--controller", args.controller,
                 "lateral controller: " + core::enum_choices(tracking::controller_names) + " (docs/TRACKING.md)")
      ->check(one_of(tracking::controller_names))
      ->capture_default_str();
  cmd.add_option("--model", args.model,
                 "vehicle model: raycast (compliant side constraint) or tire (explicit Fiala forces)")
      ->check(one_of(vehicle::model_names))
      ->capture_default_str();
  cmd.add_option("--vehicle", args.vehicle_file, "vehicle parameters JSON (defaults: a compact SUV)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--gains", args.gains_file, "controller gains JSON")->check(CLI::ExistingFile);
  cmd.add_option("--thresholds", args.thresholds_file, "feasibility thresholds JSON")->check(CLI::ExistingFile);
}

// track --trajectory: the trajectory as a plan on the road, tracked; nothing is
// written until both have succeeded.
void track_trajectory_command(const TrackArgs& args) {
  if (args.out.empty()) throw InputError(kCommandLine, "--out", "", "track --trajectory needs a run directory");
  const output::RunDirectory to(args.out);
  output::check_output_directory(to.path());
  const app::TrackSpec spec = args.spec();
  std::optional<scenarios::ScenarioRef> road;  // without one: a lane through the trajectory, DIR/lane.csv
  if (args.road_given->count() > 0) road = args.road.ref();
  const app::TrajectoryRun run = app::track_trajectory(args.trajectory, road, to.lane_csv(), spec, args.time_step);
  app::write_trajectory_run(to, run);
  std::cout << drives::brief_report(run.on_route.check, run.trajectory) << app::brief_report(run.on_route.plan, to)
            << app::brief_report(run.tracked, to);
}

void track_command(const TrackArgs& args) {
  if (!args.trajectory.empty()) return track_trajectory_command(args);
  if (args.plan_dir.empty()) throw InputError(kCommandLine, "--plan/--trajectory", "", "give one: what to track");
  const output::RunDirectory from(args.plan_dir), to(args.out.empty() ? args.plan_dir : args.out);
  const app::TrackSpec spec = args.spec();
  const app::PlanOnRoute p = app::load_plan(from);
  output::check_output_directory(to.path());
  const app::TrackResult result = app::track(p.plan, p.route, spec);
  to.write_tracking(result.log, result.report, spec.vehicle, &from);  // --out elsewhere: the plan goes with it
  std::cout << app::brief_report(result, to);
  if (!fs::equivalent(from.path(), to.path()))
    std::cout << "copied        " << from.plan_csv().string() << ", " << from.summary_json().string() << " into "
              << to.path().string() << "\n";
}

// --- render and plot ---------------------------------------------------------

struct RenderArgs {
  std::string run_dir, out, frames_dir, camera = "chase", gl_backend = "auto";
  int width = 1280, height = 720;
  double fps = 30.0;
  std::optional<double> start, end;

  render::VideoOptions options(const fs::path& mp4, const fs::path& frames) const {
    render::VideoOptions o;
    o.width = width, o.height = height, o.fps = fps, o.camera = render::parse_camera(camera, kCommandLine);
    o.start = start, o.end = end, o.mp4 = mp4, o.frames_dir = frames;
    o.gl_backend = render::parse_gl_backend(gl_backend);
    o.source = kCommandLine;
    return o;
  }
};

void add_render_options(CLI::App& cmd, RenderArgs& args, bool standalone) {
  if (standalone) {
    cmd.add_option("--run", args.run_dir, "run directory (plan.csv, summary.json; achieved.csv when tracked)")
        ->required();
    cmd.add_option("--out", args.out, "MP4 file to write (H.264, yuv420p)");
    cmd.add_option("--frames-dir", args.frames_dir, "directory for a PNG sequence frame_000001.png, ...");
  }
  cmd.add_option("--width", args.width, "frame width, px")->capture_default_str();
  cmd.add_option("--height", args.height, "frame height, px")->capture_default_str();
  cmd.add_option("--fps", args.fps, "frames per second")->capture_default_str();
  cmd.add_option("--camera", args.camera, "chase, top or overview")
      ->check(CLI::IsMember({"chase", "top", "overview"}))
      ->capture_default_str();
  cmd.add_option("--gl-backend", args.gl_backend, "offscreen OpenGL: auto (EGL, else OSMesa), egl or osmesa")
      ->check(CLI::IsMember({"auto", "egl", "osmesa"}))
      ->capture_default_str();
  if (standalone) {
    cmd.add_option("--start", args.start, "first frame's time, s");
    cmd.add_option("--end", args.end, "last frame's time, s");
  }
}

std::function<void(int, int)> frame_progress(const Common& common) {
  return [&common](int done, int total) {
    if ((done % 10 != 0 && done != total) || !common.due(done == total)) return;
    if (common.terminal())
      std::cerr << "\rcalmride: rendering frame " << done << "/" << total << (done == total ? "\n" : "") << std::flush;
    else
      std::cerr << "calmride: rendering frame " << done << "/" << total << "\n";
  };
}

void render_command(const RenderArgs& args, const Common& common) {
  const render::VideoOptions options = args.options(args.out, args.frames_dir);
  const render::VideoStats stats =
      render::render_video(render::load_run(args.run_dir), options, frame_progress(common));
  std::cout << app::brief_report(stats, options);
}

void plot_command(const std::string& run_dir, const std::vector<std::string>& compare, const std::string& format,
                  const std::string& out) {
  const fs::path file = app::plot(run_dir, std::vector<fs::path>(compare.begin(), compare.end()), format, out);
  std::cout << "written       " << file.string() << "\n";
}

// --- human drives ------------------------------------------------------------

std::pair<double, double> parse_interval(const std::string& text, const std::string& field) {
  const auto colon = text.find(':');
  char* end = nullptr;
  const double t0 = std::strtod(text.c_str(), &end);
  const double t1 = colon == std::string::npos ? 0.0 : std::strtod(text.c_str() + colon + 1, nullptr);
  if (colon == std::string::npos || end != text.c_str() + colon || !(t1 > t0))
    throw InputError(kCommandLine, field, text, "expected T0:T1 with T0 < T1, in seconds");
  return {t0, t1};
}

void evaluate_command(const std::string& log_file, const std::string& scenario, const std::string& out,
                      const std::string& compare) {
  const app::Evaluation e = app::evaluate(log_file, scenario, out, compare);
  const drives::Reconstruction& r = e.reconstruction;
  const nlohmann::json& summary = e.summary;
  const fs::path dir(out);
  std::cout << drives::brief_report(r, e.scenario) << "written       " << (dir / "reconstructed.csv").string() << ", "
            << (dir / "summary.json").string() << ", " << (dir / "figure_fusion.png").string()
            << (compare.empty() ? "" : ", " + (dir / "figure_compare.png").string()) << "\n";
  auto relative = [](double pct) {
    return fixed(std::abs(pct), 1) + (pct >= 0.0 ? "% below the drive" : "% above the drive");
  };
  if (!summary.contains("planners")) return;
  for (auto it = summary["planners"].begin(); it != summary["planners"].end(); ++it) {
    const nlohmann::json& p = it.value();
    if (p["d_ms_at_drive_time"].is_null()) {
      std::cout << "planner " << it.key() << "    the drive's travel time is outside its curve\n";
      continue;
    }
    std::cout << "planner " << it.key() << "    at the same travel time: D_MS "
              << fixed(p["d_ms_at_drive_time"].get<double>(), 2) << " ("
              << relative(p["d_ms_improvement_pct"].get<double>()) << "), D_MA "
              << fixed(p["d_ma_at_drive_time"].get<double>(), 2) << " ("
              << relative(p["d_ma_improvement_pct"].get<double>()) << ")\n";
  }
}

// --- studies -----------------------------------------------------------------

void tune_command(const std::string& plan_dir, const std::string& controller, const std::string& model,
                  const std::string& space_file, app::sweep::TuneOptions options, const std::string& out,
                  const Common& common) {
  const app::PlanOnRoute p = app::load_plan(output::RunDirectory(plan_dir));
  options.source = kCommandLine;
  options.controller = tracking::parse_controller(controller, kCommandLine);
  options.model = vehicle::parse_model(model, kCommandLine);
  if (!space_file.empty()) options.space = app::sweep::read_space(space_file);
  const std::vector<app::sweep::TuneParam> space =
      options.space.empty() ? app::sweep::default_space(options.controller) : options.space;
  const app::sweep::TuneResult r = app::sweep::tune(p.plan, p.route, options, common.status_line());
  common.end_status_line();
  const fs::path dir(out);
  app::sweep::write_tune_outputs(r, space, options, dir,
                                 "tuning " + controller + " on " + model + (options.robust ? " (robust)" : ""));
  const auto& d = r.evaluations.front();
  const auto& b = r.evaluations[r.best];
  std::cout << "tuned         " << r.evaluations.size() << " evaluations; "
            << core::enum_name(app::sweep::tune_metric_names, options.metric) << " defaults " << number_text(d.metric)
            << (d.feasible ? "" : " (infeasible)") << ", best " << number_text(b.metric)
            << (b.feasible ? "" : " (infeasible)") << " at";
  for (std::size_t i = 0; i < space.size(); ++i) std::cout << " " << space[i].name << " = " << number_text(b.values[i]);
  std::cout << "\nwritten       " << (dir / "gains.json").string() << ", " << (dir / "tune.csv").string() << ", "
            << (dir / "figure_tune.png").string() << "\n";
}

// The main job: a12-exit, MS, integral, 69 s; tracked, figure, video.
// The main job's plan: MS, integral; on the default scenario at the paper's
// 69 s, elsewhere at the --weight or --target-time given.
struct RunPlanArgs {
  ScenarioArgs scenario;
  std::optional<double> weight, target_time;
};

void run_command(const std::string& root, const RunPlanArgs& run_args, const TrackArgs& track_args,
                 const RenderArgs& render_args, bool no_video, const Common& common) {
  PlanArgs plan_args;
  plan_args.scenario = run_args.scenario;
  plan_args.weight = run_args.weight, plan_args.target_time = run_args.target_time;
  const scenarios::ScenarioRef ref = run_args.scenario.ref();
  if (!plan_args.weight && !plan_args.target_time) {
    if (scenarios::to_string(ref) != scenarios::default_scenario_name)
      throw InputError(kCommandLine, "weight/target_time", "",
                       "give one for scenarios other than " + std::string(scenarios::default_scenario_name) +
                           " (its 69 s is the paper's)");
    plan_args.target_time = 69.0;
  }
  const std::string name = scenarios::load_scenario(ref).name;
  const std::string label =
      plan_args.target_time ? number_text(*plan_args.target_time) + "s" : "W" + number_text(*plan_args.weight);
  const output::RunDirectory dir(fs::path(root) / (name + "-ms-integral-" + label));
  app::RunSteps steps;
  steps.plan = plan_args.spec();
  steps.track = track_args.spec();
  if (!track_args.vehicle_file.empty()) app::set_car(steps, steps.track->vehicle);
  steps.figure = true;
  if (!no_video) steps.video = render_args.options(dir.path() / "video.mp4", "");
  const app::RunOutcome outcome = app::run(steps, dir, common.lines(), frame_progress(common));
  std::cout << app::brief_report(*outcome.plan, dir) << app::brief_report(*outcome.tracked, dir) << "written       "
            << outcome.figure->string() << "\n";
  if (outcome.video) std::cout << app::brief_report(*outcome.video, *steps.video);
  std::cout << "run directory " << dir.path().string() << "\n";
}

// The values of the flags of the commands on human drives and passengers (synth-log, evaluate, sickness).
struct HumanDriveArgs {
  std::string synth_run, synth_out, synth_outage;
  drives::SynthOptions synth;
  std::string eval_log, eval_out, eval_compare;
  ScenarioArgs eval_scenario;
  std::string sick_run, sick_motion, sick_model = "in1", sick_seat, sick_use = "auto", sick_out;
  int sick_repeat = 1;
};

void sickness_command(const HumanDriveArgs& a) {
  app::SicknessSpec spec;
  spec.source = kCommandLine;
  spec.options.model = planner::parse_sickness_model(a.sick_model, kCommandLine);
  if (!a.sick_seat.empty()) spec.options.seat = app::parse_seat(a.sick_seat, kCommandLine);
  spec.repeat = a.sick_repeat;
  if (a.sick_use != "auto") spec.use = core::parse_enum(app::scored_motion_names, a.sick_use, kCommandLine, "use");
  if (a.sick_run.empty() == a.sick_motion.empty())
    throw InputError(kCommandLine, "--run/--motion", "", "give exactly one of them");
  if (!a.sick_motion.empty() && a.sick_out.empty())
    throw InputError(kCommandLine, "--out", "", "is required with --motion");
  const fs::path out = a.sick_out.empty() ? fs::path(a.sick_run) : fs::path(a.sick_out);
  output::check_output_directory(out);
  const app::SicknessResult r =
      a.sick_run.empty() ? app::sickness_of_motion_file(a.sick_motion, spec) : app::sickness_of_run(a.sick_run, spec);
  const fs::path summary = a.sick_run.empty() ? fs::path() : output::RunDirectory(a.sick_run).summary_json();
  app::write_sickness(out, r, spec, summary);
  std::cout << app::brief_report(r, spec) << "written       " << (out / "sickness.csv").string() << ", "
            << (out / "sickness.json").string()
            << (!summary.empty() && fs::exists(summary) ? ", " + summary.string() + " (sickness)" : "") << "\n";
}

void add_human_drive_commands(CLI::App& app, HumanDriveArgs& a) {
  auto* synth_cmd = app.add_subcommand("synth-log", "a realistic GPS + IMU log from a simulated drive (achieved.csv)");
  synth_cmd->add_option("--run", a.synth_run, "run directory holding achieved.csv")->required();
  synth_cmd->add_option("--gps-rate", a.synth.gps_rate, "GPS rate, Hz")->capture_default_str();
  synth_cmd->add_option("--imu-rate", a.synth.imu_rate, "IMU rate, Hz")->capture_default_str();
  synth_cmd->add_option("--gps-noise", a.synth.gps_noise, "GPS position noise, m (std per axis)")
      ->capture_default_str();
  synth_cmd->add_option("--imu-noise", a.synth.imu_noise, "IMU acceleration noise, m/s^2 (std)")->capture_default_str();
  synth_cmd->add_option("--imu-bias", a.synth.imu_bias, "IMU acceleration bias, m/s^2 (both axes)")
      ->capture_default_str();
  synth_cmd->add_option("--outage", a.synth_outage, "GPS outage T0:T1, s (e.g. 20:35)");
  synth_cmd->add_option("--seed", a.synth.seed, "random seed")->capture_default_str();
  synth_cmd->add_option("--out", a.synth_out, "log file to write (CSV)")->required();
  synth_cmd->callback([&a] {
    if (!a.synth_outage.empty()) a.synth.outage = parse_interval(a.synth_outage, "outage");
    drives::validate(a.synth, kCommandLine);
    const tracking::SimLog log = output::RunDirectory(a.synth_run).read_log();
    output::write_file_atomic(a.synth_out, drives::synth_log_csv(app::truth_of(log), a.synth, a.synth_run));
    std::cout << "written       " << a.synth_out << "\n";
  });

  auto* eval_cmd =
      app.add_subcommand("evaluate", "reconstruct a human drive from a GPS + IMU log and score its comfort");
  eval_cmd->add_option("--log", a.eval_log, "drive log CSV (docs/DRIVES.md)")->required()->check(CLI::ExistingFile);
  add_scenario_options(*eval_cmd, a.eval_scenario, "the route driven");
  eval_cmd->add_option("--out", a.eval_out, "directory for reconstructed.csv, summary.json and figure_fusion.png")
      ->required();
  eval_cmd->add_option("--compare", a.eval_compare,
                       "a sweep directory: place the drive on its integral planners' trade-off curves");
  eval_cmd->callback(
      [&a] { evaluate_command(a.eval_log, scenarios::to_string(a.eval_scenario.ref()), a.eval_out, a.eval_compare); });

  auto* sick_cmd =
      app.add_subcommand("sickness", "predicted motion sickness incidence (MSI, %) of a run or a head-frame motion");
  sick_cmd->add_option("--run", a.sick_run, "run directory: its achieved, reconstructed or planned motion")
      ->check(CLI::ExistingDirectory);
  sick_cmd->add_option("--motion", a.sick_motion, "head-frame motion CSV: t,fx,fy,fz (m/s^2),wx,wy,wz (rad/s)")
      ->check(CLI::ExistingFile);
  sick_cmd
      ->add_option("--use", a.sick_use,
                   "which motion of the run: auto (achieved, else reconstructed, else planned), achieved, planned, "
                   "reconstructed")
      ->check(CLI::IsMember({"auto", "achieved", "planned", "reconstructed"}))
      ->capture_default_str();
  sick_cmd->add_option("--model", a.sick_model, "in1 (Inoue, Liu & Wada 2023) or wada2018")->capture_default_str();
  sick_cmd->add_option(
      "--seat", a.sick_seat,
      "head position x,y,z, m, vehicle frame from the centre of mass (default -0.2,-0.37,0.65: front passenger)");
  sick_cmd->add_option("--repeat", a.sick_repeat, "drive the motion N times back to back (laps)")
      ->capture_default_str();
  sick_cmd->add_option("--out", a.sick_out,
                       "directory for sickness.csv and sickness.json (default: the run directory)");
  sick_cmd->callback([&a] { sickness_command(a); });
}

// The values of the study commands' flags (they live as long as the parser).
struct StudyArgs {
  std::string sweep_config, sweep_out = "output/sweep", sweep_shard = "0/1";
  bool sweep_keep_plans = false;
  int sweep_jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::string> merge_dirs;
  std::string merge_out, report_dir, report_out;
  std::string tune_plan, tune_controller = "stanley", tune_model = "tire", tune_space, tune_out;
  std::string tune_method = "nelder-mead", tune_metric = "rms_lat_error";
  app::sweep::TuneOptions tune_options;
};

// tune: a controller's gains searched with the closed loop.
void add_tune_command(CLI::App& app, StudyArgs& a, const Common& common) {
  auto* tune_cmd = app.add_subcommand(
      "tune", "search a controller's gains with the closed loop; writes gains.json usable by track --gains");
  tune_cmd->add_option("--plan", a.tune_plan, "run directory with the plan to track")->required();
  tune_cmd->add_option("--controller", a.tune_controller, core::enum_choices(tracking::controller_names))
      ->check(one_of(tracking::controller_names))
      ->capture_default_str();
  tune_cmd->add_option("--model", a.tune_model, core::enum_choices(vehicle::model_names))
      ->check(one_of(vehicle::model_names))
      ->capture_default_str();
  tune_cmd->add_option("--space", a.tune_space, "search space JSON (default: the controller's two main gains)")
      ->check(CLI::ExistingFile);
  tune_cmd->add_option("--method", a.tune_method, core::enum_choices(app::sweep::tune_method_names))
      ->check(one_of(app::sweep::tune_method_names))
      ->capture_default_str();
  tune_cmd->add_option("--metric", a.tune_metric, core::enum_choices(app::sweep::tune_metric_names))
      ->check(one_of(app::sweep::tune_metric_names))
      ->capture_default_str();
  tune_cmd->add_option("--max-evaluations", a.tune_options.max_evaluations, "Nelder-Mead budget")
      ->capture_default_str();
  tune_cmd->add_flag("--robust", a.tune_options.robust,
                     "optimise the worst case over mass +-15%, mu 0.6-1.0, CoG height +-10%");
  tune_cmd->add_option("--out", a.tune_out, "directory for gains.json, tune.csv and figure_tune.png")->required();
  tune_cmd->callback([&a, &common] {
    a.tune_options.method = core::parse_enum(app::sweep::tune_method_names, a.tune_method, kCommandLine, "method");
    a.tune_options.metric = core::parse_enum(app::sweep::tune_metric_names, a.tune_metric, kCommandLine, "metric");
    tune_command(a.tune_plan, a.tune_controller, a.tune_model, a.tune_space, a.tune_options, a.tune_out, common);
  });
}

void add_study_commands(CLI::App& app, StudyArgs& a, const Common& common) {
  auto* sweep_cmd =
      app.add_subcommand("sweep", "run a parameter sweep (plans, optionally tracked) into DIR/results.csv");
  sweep_cmd->add_option("--config", a.sweep_config, "sweep config JSON (docs/STUDIES.md)")
      ->required()
      ->check(CLI::ExistingFile);
  sweep_cmd->add_option("--jobs", a.sweep_jobs, "runs at a time (default: all cores)")->check(kPositive);
  sweep_cmd->add_option("--shard", a.sweep_shard, "run only shard I of N (I/N), for batch schedulers")
      ->capture_default_str();
  sweep_cmd->add_option("--out", a.sweep_out, "sweep directory")->capture_default_str();
  sweep_cmd->add_flag(
      "--keep-plans", a.sweep_keep_plans,
      "keep each run's plan.csv and summary.json in DIR/runs/ID/ (report draws motion profiles from them)");
  sweep_cmd->callback([&a, &common] {
    const std::vector<app::sweep::RunSpec> all = app::sweep::expand(read_json_file(a.sweep_config), a.sweep_config);
    const std::vector<app::sweep::RunSpec> mine =
        app::sweep::select_shard(all, app::sweep::parse_shard(a.sweep_shard, kCommandLine));
    const app::sweep::SweepSummary s =
        app::sweep::run_sweep(mine, a.sweep_out, a.sweep_jobs, common.status_line(), a.sweep_keep_plans);
    common.end_status_line();
    std::cout << "sweep         " << s.total << " runs in this shard (" << all.size() << " in all): " << s.done
              << " done, " << s.failed << " failed, " << s.skipped << " already had results; " << fixed(s.wall_s, 1)
              << " s\n"
              << "written       " << (fs::path(a.sweep_out) / "results.csv").string() << "\n";
  });

  auto* merge_cmd = app.add_subcommand("merge", "join shard directories of a sweep; report missing and duplicate runs");
  merge_cmd->add_option("dirs", a.merge_dirs, "shard directories")->required();
  merge_cmd->add_option("--out", a.merge_out, "directory for the merged results.csv")->required();
  merge_cmd->callback([&a] {
    const app::sweep::MergeReport r =
        app::sweep::merge(std::vector<fs::path>(a.merge_dirs.begin(), a.merge_dirs.end()), a.merge_out);
    std::cout << "merged        " << r.runs << " runs into " << (fs::path(a.merge_out) / "results.csv").string()
              << "\n";
    std::cout << "missing       " << r.missing.size() << (r.missing.empty() ? "" : ":");
    for (const auto& id : r.missing) std::cout << " " << id;
    std::cout << "\nduplicates    " << r.duplicates.size() << (r.duplicates.empty() ? "" : ":");
    for (const auto& id : r.duplicates) std::cout << " " << id;
    std::cout << "\n";
  });

  auto* report_cmd =
      app.add_subcommand("report", "figures and markdown tables of a sweep's results (the paper's studies)");
  report_cmd->add_option("--results", a.report_dir, "sweep directory")->required();
  report_cmd->add_option("--out", a.report_out, "directory for the report (default: the sweep directory)");
  report_cmd->callback([&a] {
    const app::sweep::ReportFiles r =
        app::sweep::write_report(a.report_dir, a.report_out.empty() ? a.report_dir : a.report_out);
    std::cout << "report        " << r.runs << " runs\n";
    for (const fs::path& f : r.files) std::cout << "written       " << f.string() << "\n";
  });

  add_tune_command(app, a, common);
}

// scenarios and route.
struct RouteCommandArgs {
  std::string list_file, out;
  ScenarioArgs scenario;
};
void add_route_commands(CLI::App& app, RouteCommandArgs& a) {
  auto* list_cmd = app.add_subcommand(
      "scenarios",
      "list the built-in scenarios, or the roads of an OpenDRIVE file or the lanelets of a CommonRoad one");
  list_cmd
      ->add_option("--file", a.list_file,
                   "an OpenDRIVE file: list its roads (id, name, length, lanes, junction); a CommonRoad scenario: its "
                   "lanelets (id, length, successors, type, speed limit) and planning problems (id, start, goal)")
      ->check(CLI::ExistingFile);
  list_cmd->callback([&a] {
    if (!a.list_file.empty()) {
      std::cout << scenarios::describe_road_file(a.list_file);
      return;
    }
    for (const auto& info : scenarios::builtin_scenarios()) std::cout << info.name << "\t" << info.description << "\n";
  });

  auto* route_cmd = app.add_subcommand(
      "route", "summarise a scenario's route; write DIR/route.csv, DIR/route.json and DIR/figure_route.png");
  add_scenario_options(*route_cmd, a.scenario);
  route_cmd->add_option("--out", a.out,
                        "directory for route.csv (stations with bounds), route.json (source, length, map frame) and "
                        "figure_route.png (map, speed bounds, curvature)");
  route_cmd->callback([&a] {
    const scenarios::Route route(scenarios::load_scenario(a.scenario.ref()));
    std::cout << scenarios::brief_report(route);
    if (a.out.empty()) return;
    const output::RunDirectory dir(a.out);
    dir.write_route(route);
    const fs::path figure = fs::path(a.out) / "figure_route.png";
    render::write_route_figure(route, figure);
    std::cout << "written       " << dir.route_csv().string() << ", " << dir.route_json().string() << ", "
              << figure.string() << "\n";
  });
}

// drive: a planner in the loop (calmride's receding-horizon planner or an external one).
struct LoopDriveArgs {
  PlanArgs plan;
  TrackArgs track;
  std::string planner = "rh";
  double deadline_ms = 0.0;
  app::DriveSpec spec;
  std::string disturbances_file;
  std::uint64_t seed = 1;
};
// --planner-cmd and how calmride talks to it (docs/PROTOCOL.md).
void add_external_planner_options(CLI::App& drive_cmd_ref, CLI::Option* planner_opt, LoopDriveArgs& a) {
  CLI::App* drive_cmd = &drive_cmd_ref;
  drive_cmd
      ->add_option("--planner-cmd", a.spec.planner_cmd,
                   "an external planner: a command (run by /bin/sh) speaking docs/PROTOCOL.md")
      ->excludes(planner_opt);
  drive_cmd->add_option("--replan-period", a.spec.replan_period, "external planner: s between re-plans")
      ->check(kPositive)
      ->capture_default_str();
  drive_cmd
      ->add_option("--preview-s", a.spec.preview_s, "external planner: stations sent ahead cover this many s at v_max")
      ->check(kPositive)
      ->capture_default_str();
  drive_cmd
      ->add_option("--max-misses", a.spec.max_misses,
                   "external planner: unusable answers in a row that stop the drive (exit 1)")
      ->check(kPositive)
      ->capture_default_str();
  drive_cmd
      ->add_option("--start-timeout", a.spec.start_timeout_s, "external planner: s to answer start and the first plan")
      ->check(kPositive)
      ->capture_default_str();
}

// calmride's receding-horizon planner in the loop: objective, Tp, Ts, W or T, solver, options.
void add_loop_planner_options(CLI::App& drive_cmd_ref, PlanArgs& plan) {
  CLI::App* drive_cmd = &drive_cmd_ref;
  drive_cmd->add_option("--objective", plan.objective, "ms or ma")
      ->check(CLI::IsMember({"ms", "ma"}))
      ->capture_default_str();
  drive_cmd->add_option("--tp", plan.preview_time, "preview time Tp, s")->capture_default_str();
  drive_cmd->add_option("--ts", plan.sampling_time, "nominal sampling (re-planning) time Ts, s")->capture_default_str();
  auto* drive_weight =
      drive_cmd->add_option("--weight", plan.weight, "weight W on travel time (rh: this or --target-time)")
          ->check(kPositive);
  drive_cmd
      ->add_option("--target-time", plan.target_time, "rh: search W over whole drives for this executed travel time, s")
      ->check(kPositive)
      ->excludes(drive_weight);
  drive_cmd->add_flag("--no-warm-start", plan.cold_start, "start every step from the heuristic guess");
  drive_cmd
      ->add_option("--solver", plan.solver,
                   "NLP solver of every step: calmride (default; Ipopt on a failed step) or ipopt (the reference)")
      ->check(one_of(planner::solver_choice_names));
  drive_cmd->add_option("--options", plan.options_file, "planner options JSON (docs/PLANNER.md)")
      ->check(CLI::ExistingFile);
}

void run_loop_drive(LoopDriveArgs& a, const Common& common) {
  app::DriveSpec spec = a.spec;
  a.plan.mode = "rh";
  spec.plan = a.plan.spec();
  spec.track = a.track.spec();
  if (!a.track.vehicle_file.empty()) app::set_car(spec, spec.track.vehicle);
  spec.deadline_ms = a.deadline_ms;
  spec.disturbances_file = a.disturbances_file;
  spec.seed = a.seed;
  app::validate(spec);  // before the output directory is touched
  const output::RunDirectory dir(a.plan.out);
  output::check_output_directory(dir.path());
  const app::DriveResult result = app::drive(spec, common.lines());
  app::write_drive(dir, result);
  std::cout << app::brief_report(result.executed, dir) << app::brief_report(result)
            << app::brief_report(result.tracked, dir) << "written       " << (dir.path() / "replans.csv").string()
            << "\n";
}

void add_loop_drive_command(CLI::App& app, LoopDriveArgs& a, const Common& common) {
  auto* drive_cmd =
      app.add_subcommand("drive",
                         "a planner in the loop (calmride's receding-horizon planner or --planner-cmd): re-plans every "
                         "Ts from the simulated car's state "
                         "(writes plan.csv, achieved.csv, wheels.csv, feasibility.json, replans.csv, summary.json)");
  add_scenario_options(*drive_cmd, a.plan.scenario);
  CLI::Option* planner_opt =
      drive_cmd->add_option("--planner", a.planner, "the planner in the loop: rh (calmride's receding-horizon planner)")
          ->check(CLI::IsMember({"rh"}))
          ->capture_default_str();
  add_external_planner_options(*drive_cmd, planner_opt, a);
  drive_cmd->add_flag("--keep-plans", a.spec.keep_plans,
                      "write every plan followed to DIR/plans/ (the video then shows the current one)");
  add_loop_planner_options(*drive_cmd, a.plan);
  drive_cmd->add_option(
      "--deadline-ms", a.deadline_ms,
      "a solve (answer) slower than this is not used (the previous plan goes on); default Ts (--replan-period); "
      "at most 1e9 (in effect none)");  // its range: app::validate(DriveSpec)
  drive_cmd
      ->add_option("--disturbances", a.disturbances_file,
                   "JSON: estimation errors, friction patches, wind gusts, actuator dead times, "
                   "speed limits revealed late (docs/TRACKING.md); over the scenario's own")
      ->check(CLI::ExistingFile);
  drive_cmd->add_option("--seed", a.seed, "seed of the estimation noise")->capture_default_str();
  add_track_options(*drive_cmd, a.track, false);
  drive_cmd->add_option("--out", a.plan.out, "run directory")->required();
  drive_cmd->callback([&a, &common] { run_loop_drive(a, common); });
}

// run: the main job.
struct MainRunArgs {
  std::string root = "output";
  RunPlanArgs plan;
  TrackArgs track;
  RenderArgs render;
  bool no_video = false;
};
void add_run_command(CLI::App& app, MainRunArgs& a, const Common& common) {
  auto* run_cmd = app.add_subcommand(
      "run", "the main job on a12-exit: plan (MS, integral, 69 s), track, figures, video, into output/<run name>/");
  run_cmd->add_option("--out-root", a.root, "directory holding run directories")->capture_default_str();
  add_scenario_options(*run_cmd, a.plan.scenario);
  auto* run_weight = run_cmd
                         ->add_option("--weight", a.plan.weight,
                                      "weight W on travel time (another scenario needs this or --target-time)")
                         ->check(kPositive);
  run_cmd->add_option("--target-time", a.plan.target_time, "travel time to plan for, s (default on a12-exit: 69)")
      ->check(kPositive)
      ->excludes(run_weight);
  run_cmd->add_flag("--no-video", a.no_video, "skip the video");
  add_track_options(*run_cmd, a.track, false);
  add_render_options(*run_cmd, a.render, false);
  run_cmd->callback([&a, &common] { run_command(a.root, a.plan, a.track, a.render, a.no_video, common); });
}

int run_cli(int argc, char** argv) {
  CLI::App app{"calmride: motion-sickness-aware motion planning and vehicle-dynamics validation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("calmride ") + CALMRIDE_VERSION);
  Common common;
  app.add_flag("-q,--quiet", common.quiet, "no progress output on stderr");
  app.add_flag("--progress", common.force_progress,
               "progress lines on stderr even when it is not a terminal (at most one per second)");
  app.fallthrough();  // -q and --progress also after the subcommand, as users type them (subcommands inherit this)

  RouteCommandArgs route_args;
  add_route_commands(app, route_args);

  PlanArgs plan_args;
  auto* plan_cmd = app.add_subcommand("plan", "plan lateral offsets and speeds (writes plan.csv, summary.json)");
  add_plan_options(*plan_cmd, plan_args);
  plan_cmd->callback([&, plan_cmd] {
    app::require_receding_mode(core::parse_enum(planner::plan_mode_names, plan_args.mode, kCommandLine, "mode"),
                               plan_cmd->count("--tp") || plan_cmd->count("--ts") || plan_cmd->count("--no-warm-start"),
                               kCommandLine, "--tp, --ts and --no-warm-start are for --mode rh");
    plan_command(plan_args, common);
  });

  TrackArgs track_args;
  auto* track_cmd = app.add_subcommand("track",
                                       "drive a plan, or another planner's trajectory (--trajectory), with a "
                                       "controller and a Bullet vehicle; feasibility report");
  add_track_options(*track_cmd, track_args, true);
  track_cmd->callback([&] { track_command(track_args); });

  RenderArgs render_args;
  auto* render_cmd = app.add_subcommand("render", "offscreen video of a run: 3D scene with planned vs achieved plots");
  add_render_options(*render_cmd, render_args, true);
  render_cmd->callback([&] { render_command(render_args, common); });

  std::string plot_run, plot_format = "png", plot_out;
  std::vector<std::string> plot_compare;
  auto* plot_cmd = app.add_subcommand("plot", "static figures of planned vs achieved motion (PNG, SVG or PDF)");
  plot_cmd->add_option("--run", plot_run, "run directory")->required();
  plot_cmd->add_option("--compare", plot_compare, "further run directories to draw beside it (e.g. MS vs MA)");
  plot_cmd->add_option("--format", plot_format, "png, svg or pdf")
      ->check(CLI::IsMember({"png", "svg", "pdf"}))
      ->capture_default_str();
  plot_cmd->add_option("--out", plot_out, "directory for the figure (default: the run directory)");
  plot_cmd->callback([&] { plot_command(plot_run, plot_compare, plot_format, plot_out); });

  HumanDriveArgs drive_args;
  add_human_drive_commands(app, drive_args);

  StudyArgs study_args;
  add_study_commands(app, study_args, common);

  LoopDriveArgs loop_drive;
  add_loop_drive_command(app, loop_drive, common);

  MainRunArgs main_run;
  add_run_command(app, main_run, common);

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  return 0;
}

// Values from the command line are named by their flags: field "target_time"
// is --target-time, "mp4" is --out, "start/end" is --start/--end.
std::string message(const InputError& e) {
  if (e.source() != kCommandLine || e.field().empty()) return e.what();
  std::string flags;
  std::size_t from = 0;
  while (from <= e.field().size()) {
    const std::size_t slash = std::min(e.field().find('/', from), e.field().size());
    std::string name = e.field().substr(from, slash - from);
    if (name.rfind("--", 0) == 0) name.erase(0, 2);  // already a flag
    for (char& c : name) c = c == '_' ? '-' : c;
    flags += (flags.empty() ? "--" : "/--") + (name == "mp4" ? std::string("out") : name);
    from = slash + 1;
  }
  return kCommandLine + ": " + flags + (e.value().empty() ? "" : " = " + e.value()) + ": " + e.problem();
}

}  // namespace

// Standard output with control characters escaped as core::printable does (line
// breaks and tabs kept): reports print names and labels from files.
class PrintableOutput final : public std::streambuf {
 public:
  explicit PrintableOutput(std::ostream& stream) : stream_(stream), target_(stream.rdbuf(this)) {}
  ~PrintableOutput() override {
    sync();
    stream_.rdbuf(target_);
  }
  PrintableOutput(const PrintableOutput&) = delete;
  PrintableOutput& operator=(const PrintableOutput&) = delete;

 protected:
  std::streamsize xsputn(const char* text, std::streamsize n) override {
    pending_.append(text, static_cast<std::size_t>(n));
    return pass_on_lines() ? n : 0;
  }
  int overflow(int c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    pending_ += static_cast<char>(c);
    return pass_on_lines() ? c : traits_type::eof();
  }
  int sync() override {
    const bool written = write(pending_);
    pending_.clear();
    return written && target_->pubsync() == 0 ? 0 : -1;
  }

 private:
  // Complete lines go on, escaped; the rest waits (a last 0xC2 may start a C1 control).
  bool pass_on_lines() {
    const std::size_t end = pending_.rfind('\n');
    if (end == std::string::npos) return true;
    const bool written = write(pending_.substr(0, end + 1));
    pending_.erase(0, end + 1);
    return written;
  }
  bool write(const std::string& raw) {
    const std::string text = calmride::core::printable(raw, true);
    return target_->sputn(text.data(), static_cast<std::streamsize>(text.size())) ==
           static_cast<std::streamsize>(text.size());
  }

  std::ostream& stream_;
  std::streambuf* target_;
  std::string pending_;
};

// One line on stderr, whatever the message holds (values from files may carry control characters).
int fail(const std::string& kind, const std::string& text, int code) {
  std::cerr << "calmride: " << kind << ": " << calmride::core::printable(text) << "\n";
  return code;
}

int main(int argc, char** argv) {
  const PrintableOutput printable_stdout(std::cout);
  try {
    return run_cli(argc, argv);
  } catch (const calmride::InputError& e) {
    return fail("error", message(e), kExitBadInput);
  } catch (const calmride::output::OutputError& e) {
    return fail("error", e.what(), kExitBadInput);
  } catch (const calmride::planner::PlanningError& e) {
    return fail("error", e.what(), kExitInternal);
  } catch (const calmride::app::PlanningFailure& e) {
    return fail("error", e.what(), kExitInternal);
  } catch (const std::exception& e) {
    return fail("internal error", e.what(), kExitInternal);
  }
}
