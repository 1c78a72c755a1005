// calmride: the command-line program. Thin: parses options, calls the libraries,
// maps errors to exit codes (0 success, 2 bad input or usage, 1 internal failure).
#include "calmride/core/csv.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/ipopt_solver.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/render/run_data.hpp"
#include "calmride/render/plot.hpp"
#include "calmride/render/video.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/drives/drive_log.hpp"
#include "calmride/tracking/feasibility.hpp"
#include "calmride/vehicle/vehicle.hpp"
#include "report.hpp"
#include "tune.hpp"
#include "sweep.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>
#include <unistd.h>

namespace {

using namespace calmride;
namespace fs = std::filesystem;

constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

// Raised when a plan cannot be produced (e.g. the solver did not converge): exit 1.
struct PlanningFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Common {
  bool quiet = false;
  bool show_progress() const { return !quiet && ::isatty(STDERR_FILENO); }
};

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

void print_route_summary(const scenarios::Route& route) {
  const scenarios::RouteSummary s = route.summary();
  const scenarios::Scenario& sc = route.scenario();
  std::cout << "scenario      " << sc.name << "\n";
  if (!sc.description.empty()) std::cout << "              " << sc.description << "\n";
  std::cout << "length        " << fixed(s.length, 1) << " m\n"
            << "stations      " << s.stations << " (spacing " << fixed(s.length / double(s.stations - 1), 3) << " m)\n"
            << "turns         " << s.left_turns + s.right_turns << " (" << s.left_turns << " left, " << s.right_turns
            << " right)\n"
            << "roundabouts   " << s.roundabouts << "\n"
            << "min radius    " << (std::isfinite(s.min_radius) ? fixed(s.min_radius, 1) + " m" : "none (straight)") << "\n"
            << "speed bounds  ";
  for (std::size_t i = 0; i < s.speed_bands.size(); ++i) {
    const auto& b = s.speed_bands[i];
    std::cout << (i ? "              " : "") << fixed(b.from, 1) << "-" << fixed(b.to, 1) << " m: " << fixed(b.v_min * 3.6, 0)
              << "-" << fixed(b.v_max * 3.6, 0) << " km/h\n";
  }
  std::cout << "initial speed " << fixed(sc.initial_speed * 3.6, 1) << " km/h, final speed "
            << (sc.final_speed ? fixed(*sc.final_speed * 3.6, 1) + " km/h" : "free") << "\n";
}

core::CsvTable route_table(const scenarios::Route& route) {
  core::CsvTable table({"s", "x", "y", "heading", "curvature", "y_min", "y_max", "v_min", "v_max"});
  for (const scenarios::Station& st : route.stations())
    table.add_row({st.s, st.centre.x, st.centre.y, st.centre.heading, st.centre.curvature, st.y_min, st.y_max, st.v_min, st.v_max});
  return table;
}

void print_plan_summary(const planner::Plan& plan, const fs::path& dir) {
  const planner::ComfortMetrics& m = plan.metrics;
  std::cout << "plan          " << plan.scenario << ", objective " << planner::to_string(plan.objective) << ", mode "
            << plan.mode << "\n"
            << "solver        " << plan.solver.status << ", " << plan.solver.iterations << " iterations, "
            << fixed(plan.solver.solve_time_s, 3) << " s over " << plan.solver.solves << " solve(s)\n"
            << "weight W      " << number_text(plan.weight) << "\n";
  if (plan.receding) {
    const planner::RecedingReport& r = *plan.receding;
    std::cout << "receding      Tp " << number_text(r.preview_time) << " s, Ts " << number_text(r.sampling_time) << " s, Np "
              << r.horizon << ": " << r.steps << " steps, " << r.fallbacks << " fallbacks, step solve median "
              << fixed(r.step_ms_median, 2) << " ms, p99 " << fixed(r.step_ms_p99, 2) << " ms, max " << fixed(r.step_ms_max, 2)
              << " ms, real-time margin Ts/p99 " << fixed(r.realtime_margin(), 1) << "\n";
  }
  std::cout
            << "travel time   " << fixed(m.travel_time, 2) << " s\n"
            << "D_MS          " << fixed(m.d_ms, 3) << " m^2/s^3 (motion " << fixed(m.d_ms_motion, 3) << ", tail "
            << fixed(m.d_ms_tail, 3) << "), MSDV " << fixed(m.msdv, 3) << " m/s^1.5\n"
            << "D_MA          " << fixed(m.d_ma, 3) << " m^2/s^3\n"
            << "MSDV ISO Wf   " << fixed(m.msdv_iso_wf, 3) << " m/s^1.5\n"
            << "peak accel.   ax " << fixed(m.peak_ax, 2) << ", ay " << fixed(m.peak_ay, 2) << ", combined "
            << fixed(m.peak_a, 2) << " m/s^2\n"
            << "written       " << (dir / "plan.csv").string() << ", " << (dir / "summary.json").string() << "\n";
}

struct PlanArgs {
  std::string scenario = scenarios::default_scenario_name;
  std::string objective = "ms";
  std::string mode = "integral";
  std::optional<double> weight, target_time;
  double preview_time = 5.0, sampling_time = 0.2;  // --tp, --ts (mode rh)
  bool cold_start = false;                          // --no-warm-start (mode rh)
  std::string options_file;
  std::string out;
  bool allow_suboptimal = false;
};

planner::Plan plan_from_args(const PlanArgs& args, const Common& common) {
  scenarios::Route route(scenarios::load_scenario(args.scenario));
  planner::PlannerOptions options;
  options.objective = planner::parse_objective(args.objective);
  if (!route.scenario().planner_overrides.is_null())
    planner::apply_options_json(route.scenario().planner_overrides, route.scenario().source + " (planner)", options);
  if (!args.options_file.empty()) planner::apply_options_json(read_json_file(args.options_file), args.options_file, options);
  if (args.weight) options.weight = *args.weight;
  planner::validate(options, "command line");
  const planner::IpoptSolver solver;
  auto progress = [&](const std::string& line) {
    if (common.show_progress()) std::cerr << "calmride: " << line << "\n";
  };
  planner::PlanRequest request;
  request.mode = args.mode;
  request.preview_time = args.preview_time, request.sampling_time = args.sampling_time;
  request.warm_start = !args.cold_start;
  request.target_time = args.target_time;
  planner::Plan plan = planner::plan_route(route, options, request, solver, progress);
  const bool builtin = route.scenario().source.rfind("<built-in ", 0) == 0;
  plan.scenario_source = builtin ? args.scenario : fs::absolute(args.scenario).string();
  if (!plan.solver.success && !args.allow_suboptimal)
    throw PlanningFailure("planning did not converge (" + plan.solver.status + ": " + plan.solver.message +
                          "); no plan written. --allow-suboptimal writes it anyway.");
  return plan;
}

struct TrackArgs {
  std::string plan_dir, out;
  std::string controller = "stanley", model = "tire";
  std::string vehicle_file, gains_file, thresholds_file;
};

void add_track_options(CLI::App& cmd, TrackArgs& args, bool standalone) {
  if (standalone) {
    cmd.add_option("--plan", args.plan_dir, "run directory holding plan.csv and summary.json")->required();
    cmd.add_option("--out", args.out, "directory for achieved.csv, wheels.csv and feasibility.json (default: --plan)");
  }
  cmd.add_option("--controller", args.controller, "lateral controller: stanley, pure-pursuit or lqr")
      ->check(CLI::IsMember({"stanley", "pure-pursuit", "lqr"}))
      ->capture_default_str();
  cmd.add_option("--model", args.model, "vehicle model: raycast (Bullet stock) or tire (slip-based)")
      ->check(CLI::IsMember({"raycast", "tire"}))
      ->capture_default_str();
  cmd.add_option("--vehicle", args.vehicle_file, "vehicle parameters JSON (defaults: a compact SUV)")->check(CLI::ExistingFile);
  cmd.add_option("--gains", args.gains_file, "controller gains JSON")->check(CLI::ExistingFile);
  cmd.add_option("--thresholds", args.thresholds_file, "feasibility thresholds JSON")->check(CLI::ExistingFile);
}

// Tracks the plan in `plan_dir`, writes the outputs to `out`, prints the verdict.
void track(const TrackArgs& args, const fs::path& plan_dir, const fs::path& out) {
  const planner::Plan plan = planner::read_plan(plan_dir);
  if (plan.scenario_source.empty())
    throw InputError((plan_dir / "summary.json").string(), "scenario_source", "", "needed to reload the route's lane bounds");
  const scenarios::Route route(scenarios::load_scenario(plan.scenario_source));
  const vehicle::VehicleParams params = args.vehicle_file.empty() ? vehicle::VehicleParams{} : vehicle::read_vehicle_params(args.vehicle_file);
  const tracking::Gains gains = args.gains_file.empty() ? tracking::Gains{} : tracking::read_gains(args.gains_file);
  const tracking::FeasibilityThresholds thresholds =
      args.thresholds_file.empty() ? tracking::FeasibilityThresholds{} : tracking::read_thresholds(args.thresholds_file);
  const vehicle::Model model = vehicle::parse_model(args.model);
  const tracking::Controller controller = tracking::parse_controller(args.controller);
  output::check_output_directory(out);
  const tracking::SimLog log = tracking::simulate(plan, params, model, controller, gains);
  tracking::FeasibilityReport report = tracking::analyse(plan, route, params, log, thresholds);
  report.controller = tracking::to_string(controller);
  report.model = vehicle::to_string(model);
  output::write_file_atomic(out / "achieved.csv", tracking::achieved_table(log).text());
  output::write_file_atomic(out / "wheels.csv", tracking::wheels_table(log).text());
  output::write_json_atomic(out / "feasibility.json", tracking::to_json(report));
  std::cout << "tracked       " << report.controller << " on the " << report.model << " model: " << log.stop_reason << " at t = "
            << fixed(log.stop_time, 2) << " s (" << fixed(log.stop_time / std::max(log.wall_time_s, 1e-9), 0) << "x real time)\n"
            << "errors        lateral RMS " << fixed(report.rms_lateral_error, 3) << " m, max " << fixed(report.max_lateral_error, 3)
            << " m; speed RMS " << fixed(report.rms_speed_error, 3) << " m/s; heading RMS " << fixed(report.rms_heading_error, 4) << " rad\n"
            << "comfort       D_MS planned " << fixed(report.d_ms.planned, 2) << ", achieved " << fixed(report.d_ms.achieved, 2)
            << "; D_MA planned " << fixed(report.d_ma.planned, 2) << ", achieved " << fixed(report.d_ma.achieved, 2) << "\n"
            << "verdict       " << (report.feasible ? "feasible" : "infeasible") << "\n";
  for (const std::string& reason : report.reasons) std::cout << "              - " << reason << "\n";
  std::cout << "written       " << (out / "achieved.csv").string() << ", " << (out / "wheels.csv").string() << ", "
            << (out / "feasibility.json").string() << "\n";
}

struct RenderArgs {
  std::string run_dir, out, frames_dir, camera = "chase";
  int width = 1280, height = 720;
  double fps = 30.0;
  std::optional<double> start, end;
};

void add_render_options(CLI::App& cmd, RenderArgs& args, bool standalone) {
  if (standalone) {
    cmd.add_option("--run", args.run_dir, "run directory (plan.csv, summary.json; achieved.csv when tracked)")->required();
    cmd.add_option("--out", args.out, "MP4 file to write (H.264, yuv420p)");
    cmd.add_option("--frames-dir", args.frames_dir, "directory for a PNG sequence frame_000001.png, ...");
  }
  cmd.add_option("--width", args.width, "frame width, px")->capture_default_str();
  cmd.add_option("--height", args.height, "frame height, px")->capture_default_str();
  cmd.add_option("--fps", args.fps, "frames per second")->capture_default_str();
  cmd.add_option("--camera", args.camera, "chase, top or overview")->check(CLI::IsMember({"chase", "top", "overview"}))->capture_default_str();
  if (standalone) {
    cmd.add_option("--start", args.start, "first frame's time, s");
    cmd.add_option("--end", args.end, "last frame's time, s");
  }
}

void render_run(const RenderArgs& args, const fs::path& run_dir, const fs::path& mp4, const fs::path& frames, const Common& common) {
  const render::RunData run = render::load_run(run_dir);
  render::VideoOptions o;
  o.width = args.width, o.height = args.height, o.fps = args.fps, o.camera = render::parse_camera(args.camera);
  o.start = args.start, o.end = args.end, o.mp4 = mp4, o.frames_dir = frames;
  const render::VideoStats stats = render::render_video(run, o, [&](int done, int total) {
    if (common.show_progress() && (done % 10 == 0 || done == total))
      std::cerr << "\rcalmride: rendering frame " << done << "/" << total << (done == total ? "\n" : "") << std::flush;
  });
  std::cout << "rendered      " << stats.frames << " frames " << args.width << "x" << args.height << " in " << fixed(stats.total_s, 1)
            << " s (" << fixed(stats.frames / stats.total_s, 1) << " fps; scene " << fixed(stats.scene_s, 1) << " s, overlay "
            << fixed(stats.overlay_s, 1) << " s, handing to the encoder " << fixed(stats.encode_s, 1) << " s)\n";
  if (!mp4.empty()) std::cout << "written       " << mp4.string() << "\n";
  if (!frames.empty()) std::cout << "written       " << frames.string() << "/frame_*.png\n";
}

void plot_runs(const std::string& run_dir, const std::vector<std::string>& compare, const std::string& format, const std::string& out) {
  std::vector<render::RunData> runs{render::load_run(run_dir)};
  for (const std::string& dir : compare) runs.push_back(render::load_run(dir));
  const fs::path dir = out.empty() ? fs::path(run_dir) : fs::path(out);
  output::prepare_directory(dir);
  const fs::path file = dir / ((compare.empty() ? "figure_motion." : "figure_compare.") + format);
  render::write_figure(runs, file);
  std::cout << "written       " << file.string() << "\n";
}

void add_plan_options(CLI::App& cmd, PlanArgs& args, bool require_out) {
  cmd.add_option("--scenario", args.scenario, "built-in scenario name or path to a scenario JSON file")->capture_default_str();
  cmd.add_option("--objective", args.objective, "ms (frequency-weighted, motion sickness) or ma (plain acceleration)")
      ->check(CLI::IsMember({"ms", "ma"}))
      ->capture_default_str();
  cmd.add_option("--mode", args.mode, "integral (one NLP over the whole route) or rh (receding horizon)")
      ->check(CLI::IsMember({"integral", "rh"}))
      ->capture_default_str();
  cmd.add_option("--tp", args.preview_time, "rh: preview time Tp, s (preview distance v Tp)")->capture_default_str();
  cmd.add_option("--ts", args.sampling_time, "rh: nominal sampling time Ts, s (Np = Tp / Ts intervals)")->capture_default_str();
  cmd.add_flag("--no-warm-start", args.cold_start, "rh: start every step from the heuristic guess instead of the shifted previous plan");
  auto* weight = cmd.add_option("--weight", args.weight, "weight W on travel time in J = D + W T")->check(CLI::PositiveNumber);
  auto* target = cmd.add_option("--target-time", args.target_time, "search W so the plan takes this travel time, s")
                     ->check(CLI::PositiveNumber);
  weight->excludes(target);
  cmd.add_option("--options", args.options_file, "planner options JSON (comfort filters, tail, solver)")->check(CLI::ExistingFile);
  auto* out = cmd.add_option("--out", args.out, "run directory for plan.csv and summary.json");
  if (require_out) out->required();
  cmd.add_flag("--allow-suboptimal", args.allow_suboptimal, "write the plan even if the solver did not converge");
}

int run_cli(int argc, char** argv) {
  CLI::App app{"calmride: motion-sickness-aware motion planning and vehicle-dynamics validation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("calmride ") + CALMRIDE_VERSION);
  Common common;
  app.add_flag("-q,--quiet", common.quiet, "no progress output on stderr");

  auto* list_cmd = app.add_subcommand("scenarios", "list the built-in scenarios");
  list_cmd->callback([] {
    for (const auto& info : scenarios::builtin_scenarios()) std::cout << info.name << "\t" << info.description << "\n";
  });

  std::string route_scenario = scenarios::default_scenario_name, route_out;
  auto* route_cmd = app.add_subcommand("route", "summarise a scenario's route and write DIR/route.csv");
  route_cmd->add_option("--scenario", route_scenario, "built-in scenario name or path to a scenario JSON file")->capture_default_str();
  route_cmd->add_option("--out", route_out, "directory for route.csv (stations with bounds)");
  route_cmd->callback([&] {
    scenarios::Route route(scenarios::load_scenario(route_scenario));
    print_route_summary(route);
    if (!route_out.empty()) {
      output::prepare_directory(route_out);
      output::write_file_atomic(fs::path(route_out) / "route.csv", route_table(route).text());
      std::cout << "written       " << (fs::path(route_out) / "route.csv").string() << "\n";
    }
  });

  PlanArgs plan_args;
  auto* plan_cmd = app.add_subcommand("plan", "plan lateral offsets and speeds (writes plan.csv, summary.json)");
  add_plan_options(*plan_cmd, plan_args, true);
  plan_cmd->callback([&] {
    if (!plan_args.weight && !plan_args.target_time) throw InputError("command line", "--weight", "", "give --weight W or --target-time T");
    output::check_output_directory(plan_args.out);
    const planner::Plan plan = plan_from_args(plan_args, common);
    planner::write_plan(plan_args.out, plan);
    print_plan_summary(plan, plan_args.out);
  });

  TrackArgs track_args;
  auto* track_cmd = app.add_subcommand("track", "drive a plan with a controller and a Bullet vehicle; feasibility report");
  add_track_options(*track_cmd, track_args, true);
  track_cmd->callback([&] { track(track_args, track_args.plan_dir, track_args.out.empty() ? track_args.plan_dir : track_args.out); });

  RenderArgs render_args;
  auto* render_cmd = app.add_subcommand("render", "offscreen video of a run: 3D scene with planned vs achieved plots");
  add_render_options(*render_cmd, render_args, true);
  render_cmd->callback([&] { render_run(render_args, render_args.run_dir, render_args.out, render_args.frames_dir, common); });

  std::string plot_run, plot_format = "png", plot_out;
  std::vector<std::string> plot_compare;
  auto* plot_cmd = app.add_subcommand("plot", "static figures of planned vs achieved motion (PNG, SVG or PDF)");
  plot_cmd->add_option("--run", plot_run, "run directory")->required();
  plot_cmd->add_option("--compare", plot_compare, "further run directories to draw beside it (e.g. MS vs MA)");
  plot_cmd->add_option("--format", plot_format, "png, svg or pdf")->check(CLI::IsMember({"png", "svg", "pdf"}))->capture_default_str();
  plot_cmd->add_option("--out", plot_out, "directory for the figure (default: the run directory)");
  plot_cmd->callback([&] { plot_runs(plot_run, plot_compare, plot_format, plot_out); });

  std::string synth_run, synth_out, synth_outage;
  drives::SynthOptions synth;
  auto* synth_cmd = app.add_subcommand("synth-log", "a realistic GPS + IMU log from a simulated drive (achieved.csv)");
  synth_cmd->add_option("--run", synth_run, "run directory holding achieved.csv")->required();
  synth_cmd->add_option("--gps-rate", synth.gps_rate, "GPS rate, Hz")->capture_default_str();
  synth_cmd->add_option("--imu-rate", synth.imu_rate, "IMU rate, Hz")->capture_default_str();
  synth_cmd->add_option("--gps-noise", synth.gps_noise, "GPS position noise, m (std per axis)")->capture_default_str();
  synth_cmd->add_option("--imu-noise", synth.imu_noise, "IMU acceleration noise, m/s^2 (std)")->capture_default_str();
  synth_cmd->add_option("--imu-bias", synth.imu_bias, "IMU acceleration bias, m/s^2 (both axes)")->capture_default_str();
  synth_cmd->add_option("--outage", synth_outage, "GPS outage T0:T1, s (e.g. 20:35)");
  synth_cmd->add_option("--seed", synth.seed, "random seed")->capture_default_str();
  synth_cmd->add_option("--out", synth_out, "log file to write (CSV)")->required();
  synth_cmd->callback([&] {
    if (!synth_outage.empty()) {
      const auto colon = synth_outage.find(':');
      char* end = nullptr;
      const double t0 = std::strtod(synth_outage.c_str(), &end);
      const double t1 = colon == std::string::npos ? 0.0 : std::strtod(synth_outage.c_str() + colon + 1, nullptr);
      if (colon == std::string::npos || end != synth_outage.c_str() + colon || !(t1 > t0))
        throw InputError("command line", "--outage", synth_outage, "expected T0:T1 with T0 < T1, in seconds");
      synth.outage = std::make_pair(t0, t1);
    }
    const tracking::SimLog log = tracking::read_sim_log(synth_run);
    std::vector<drives::TruthSample> truth;
    for (const tracking::LogRow& r : log.rows) truth.push_back({r.t, r.x, r.y, r.heading, r.v, r.ax, r.ay});
    output::write_file_atomic(synth_out, drives::synth_log_csv(truth, synth, synth_run));
    std::cout << "written       " << synth_out << "\n";
  });

  std::string eval_log, eval_scenario = scenarios::default_scenario_name, eval_out, eval_compare;
  auto* eval_cmd = app.add_subcommand("evaluate", "reconstruct a human drive from a GPS + IMU log and score its comfort");
  eval_cmd->add_option("--log", eval_log, "drive log CSV (docs/DRIVES.md)")->required()->check(CLI::ExistingFile);
  eval_cmd->add_option("--scenario", eval_scenario, "the route driven (built-in name or file)")->capture_default_str();
  eval_cmd->add_option("--out", eval_out, "directory for reconstructed.csv, summary.json and figure_fusion.png")->required();
  eval_cmd->add_option("--compare", eval_compare, "a sweep directory: place the drive on its integral planners' trade-off curves");
  eval_cmd->callback([&] {
    const scenarios::Route route(scenarios::load_scenario(eval_scenario));
    const drives::DriveLog log = drives::read_drive_log(eval_log, route);
    const drives::Reconstruction r = drives::reconstruct(log, route);
    const planner::ComfortMetrics& m = r.metrics;
    const fs::path dir(eval_out);
    output::prepare_directory(dir);
    output::write_file_atomic(dir / "reconstructed.csv", drives::reconstruction_table(r).text());
    nlohmann::json summary = {{"scenario", route.scenario().name}, {"log", eval_log}, {"travel_time_s", r.t_end - r.t_start},
                              {"t_start_s", r.t_start}, {"t_end_s", r.t_end}, {"d_ms", m.d_ms}, {"d_ma", m.d_ma}, {"msdv", m.msdv},
                              {"msdv_iso_wf", m.msdv_iso_wf}, {"peak_ax", m.peak_ax}, {"peak_ay", m.peak_ay}, {"peak_a", m.peak_a},
                              {"gps_outages", r.outages}, {"filled_fixes", r.filled_fixes}};
    if (!eval_compare.empty()) summary["planners"] = sweep::compare_drive(eval_compare, r.t_end - r.t_start, m.d_ms, m.d_ma, dir);
    output::write_json_atomic(dir / "summary.json", summary);
    render::write_fusion_figure(log, r, dir / "figure_fusion.png");
    std::cout << "drive         " << route.scenario().name << ": travel time " << fixed(r.t_end - r.t_start, 2) << " s, "
              << r.outages << " GPS outage(s), " << r.filled_fixes << " fixes interpolated\n"
              << "comfort       D_MS " << fixed(m.d_ms, 2) << ", D_MA " << fixed(m.d_ma, 2) << " m^2/s^3, MSDV " << fixed(m.msdv, 3)
              << ", ISO Wf " << fixed(m.msdv_iso_wf, 3) << " m/s^1.5; peaks ax " << fixed(m.peak_ax, 2) << ", ay " << fixed(m.peak_ay, 2)
              << " m/s^2\n"
              << "written       " << (dir / "reconstructed.csv").string() << ", " << (dir / "summary.json").string() << ", "
              << (dir / "figure_fusion.png").string() << (eval_compare.empty() ? "" : ", " + (dir / "figure_compare.png").string()) << "\n";
    auto relative = [](double pct) { return fixed(std::abs(pct), 1) + (pct >= 0.0 ? "% below the drive" : "% above the drive"); };
    if (summary.contains("planners"))
      for (auto it = summary["planners"].begin(); it != summary["planners"].end(); ++it) {
        const nlohmann::json& p = it.value();
        if (p["d_ms_at_drive_time"].is_null()) {
          std::cout << "planner " << it.key() << "    the drive's travel time is outside its curve\n";
          continue;
        }
        std::cout << "planner " << it.key() << "    at the same travel time: D_MS " << fixed(p["d_ms_at_drive_time"].get<double>(), 2) << " ("
                  << relative(p["d_ms_improvement_pct"].get<double>()) << "), D_MA " << fixed(p["d_ma_at_drive_time"].get<double>(), 2)
                  << " (" << relative(p["d_ma_improvement_pct"].get<double>()) << ")\n";
      }
  });

  std::string sweep_config, sweep_out = "output/sweep", sweep_shard = "0/1";
  int sweep_jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  auto* sweep_cmd = app.add_subcommand("sweep", "run a parameter sweep (plans, optionally tracked) into DIR/results.csv");
  sweep_cmd->add_option("--config", sweep_config, "sweep config JSON (docs/STUDIES.md)")->required()->check(CLI::ExistingFile);
  sweep_cmd->add_option("--jobs", sweep_jobs, "runs at a time (default: all cores)")->check(CLI::PositiveNumber);
  sweep_cmd->add_option("--shard", sweep_shard, "run only shard I of N (I/N), for batch schedulers")->capture_default_str();
  sweep_cmd->add_option("--out", sweep_out, "sweep directory")->capture_default_str();
  sweep_cmd->callback([&] {
    const std::vector<sweep::RunSpec> all = sweep::expand(read_json_file(sweep_config), sweep_config);
    const std::vector<sweep::RunSpec> mine = sweep::select_shard(all, sweep::parse_shard(sweep_shard));
    const sweep::SweepSummary s = sweep::run_sweep(mine, sweep_out, sweep_jobs, [&](const std::string& line) {
      if (common.show_progress()) std::cerr << "\rcalmride: " << line << "   " << std::flush;
    });
    if (common.show_progress()) std::cerr << "\n";
    std::cout << "sweep         " << s.total << " runs in this shard (" << all.size() << " in all): " << s.done << " done, " << s.failed
              << " failed, " << s.skipped << " already had results; " << fixed(s.wall_s, 1) << " s\n"
              << "written       " << (fs::path(sweep_out) / "results.csv").string() << "\n";
  });

  std::vector<std::string> merge_dirs;
  std::string merge_out;
  auto* merge_cmd = app.add_subcommand("merge", "join shard directories of a sweep; report missing and duplicate runs");
  merge_cmd->add_option("dirs", merge_dirs, "shard directories")->required();
  merge_cmd->add_option("--out", merge_out, "directory for the merged results.csv")->required();
  merge_cmd->callback([&] {
    std::vector<fs::path> dirs(merge_dirs.begin(), merge_dirs.end());
    const sweep::MergeReport r = sweep::merge(dirs, merge_out);
    std::cout << "merged        " << r.runs << " runs into " << (fs::path(merge_out) / "results.csv").string() << "\n";
    std::cout << "missing       " << r.missing.size() << (r.missing.empty() ? "" : ":");
    for (const auto& id : r.missing) std::cout << " " << id;
    std::cout << "\nduplicates    " << r.duplicates.size() << (r.duplicates.empty() ? "" : ":");
    for (const auto& id : r.duplicates) std::cout << " " << id;
    std::cout << "\n";
  });

  std::string report_dir, report_out;
  auto* report_cmd = app.add_subcommand("report", "figures and markdown tables of a sweep's results (the paper's studies)");
  report_cmd->add_option("--results", report_dir, "sweep directory")->required();
  report_cmd->add_option("--out", report_out, "directory for the report (default: the sweep directory)");
  report_cmd->callback([&] {
    const sweep::ReportFiles r = sweep::write_report(report_dir, report_out.empty() ? report_dir : report_out);
    std::cout << "report        " << r.runs << " runs\n";
    for (const fs::path& f : r.files) std::cout << "written       " << f.string() << "\n";
  });

  std::string tune_plan, tune_controller = "stanley", tune_model = "tire", tune_space, tune_out;
  sweep::TuneOptions tune_options;
  auto* tune_cmd = app.add_subcommand("tune", "search a controller's gains with the closed loop; writes gains.json usable by track --gains");
  tune_cmd->add_option("--plan", tune_plan, "run directory with the plan to track")->required();
  tune_cmd->add_option("--controller", tune_controller, "stanley, pure-pursuit or lqr")->check(CLI::IsMember({"stanley", "pure-pursuit", "lqr"}))->capture_default_str();
  tune_cmd->add_option("--model", tune_model, "raycast or tire")->check(CLI::IsMember({"raycast", "tire"}))->capture_default_str();
  tune_cmd->add_option("--space", tune_space, "search space JSON (default: the controller's two main gains)")->check(CLI::ExistingFile);
  tune_cmd->add_option("--method", tune_options.method, "grid or nelder-mead")->check(CLI::IsMember({"grid", "nelder-mead"}))->capture_default_str();
  tune_cmd->add_option("--metric", tune_options.metric, "rms_lat_error, max_lat_error, rms_speed_error or d_ms_gap")->capture_default_str();
  tune_cmd->add_option("--max-evaluations", tune_options.max_evaluations, "Nelder-Mead budget")->capture_default_str();
  tune_cmd->add_flag("--robust", tune_options.robust, "optimise the worst case over mass +-15%, mu 0.6-1.0, CoG height +-10%");
  tune_cmd->add_option("--out", tune_out, "directory for gains.json, tune.csv and figure_tune.png")->required();
  tune_cmd->callback([&] {
    const planner::Plan plan = planner::read_plan(tune_plan);
    const scenarios::Route route(scenarios::load_scenario(plan.scenario_source));
    tune_options.controller = tracking::parse_controller(tune_controller);
    tune_options.model = vehicle::parse_model(tune_model);
    if (!tune_space.empty()) tune_options.space = sweep::read_space(tune_space);
    const std::vector<sweep::TuneParam> space = tune_options.space.empty() ? sweep::default_space(tune_options.controller) : tune_options.space;
    const sweep::TuneResult r = sweep::tune(plan, route, tune_options, [&](const std::string& line) {
      if (common.show_progress()) std::cerr << "\rcalmride: " << line << "      " << std::flush;
    });
    if (common.show_progress()) std::cerr << "\n";
    const fs::path dir(tune_out);
    sweep::write_tune_outputs(r, space, tune_options, dir, "tuning " + tune_controller + " on " + tune_model + (tune_options.robust ? " (robust)" : ""));
    const auto& d = r.evaluations.front();
    const auto& b = r.evaluations[r.best];
    std::cout << "tuned         " << r.evaluations.size() << " evaluations; " << tune_options.metric << " defaults " << number_text(d.metric)
              << (d.feasible ? "" : " (infeasible)") << ", best " << number_text(b.metric) << (b.feasible ? "" : " (infeasible)") << " at";
    for (std::size_t i = 0; i < space.size(); ++i) std::cout << " " << space[i].name << " = " << number_text(b.values[i]);
    std::cout << "\nwritten       " << (dir / "gains.json").string() << ", " << (dir / "tune.csv").string() << ", "
              << (dir / "figure_tune.png").string() << "\n";
  });

  std::string run_root = "output";
  TrackArgs run_track;
  RenderArgs run_render;
  bool no_video = false;
  auto* run_cmd = app.add_subcommand("run", "the main job on a12-exit: plan (MS, integral, 69 s), track, figures, video, into output/<run name>/");
  run_cmd->add_option("--out-root", run_root, "directory holding run directories")->capture_default_str();
  run_cmd->add_flag("--no-video", no_video, "skip the video");
  add_track_options(*run_cmd, run_track, false);
  add_render_options(*run_cmd, run_render, false);
  run_cmd->callback([&] {
    PlanArgs args;
    args.target_time = 69.0;
    const fs::path dir = fs::path(run_root) / "a12-exit-ms-integral-69s";
    output::check_output_directory(dir);
    const planner::Plan plan = plan_from_args(args, common);
    planner::write_plan(dir, plan);
    print_plan_summary(plan, dir);
    track(run_track, dir, dir);
    plot_runs(dir.string(), {}, "png", "");
    if (!no_video) render_run(run_render, dir, dir / "video.mp4", "", common);
    std::cout << "run directory " << dir.string() << "\n";
  });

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

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_cli(argc, argv);
  } catch (const calmride::InputError& e) {
    std::cerr << "calmride: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const calmride::output::OutputError& e) {
    std::cerr << "calmride: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const calmride::planner::PlanningError& e) {
    std::cerr << "calmride: error: " << e.what() << "\n";
    return kExitInternal;
  } catch (const PlanningFailure& e) {
    std::cerr << "calmride: error: " << e.what() << "\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "calmride: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}
