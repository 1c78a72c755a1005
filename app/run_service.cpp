#include "run_service.hpp"
#include "report.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/fallback_solver.hpp"
#include "calmride/planner/interior_point.hpp"
#include "calmride/planner/ipopt_solver.hpp"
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
#include <random>

namespace calmride::app {
namespace fs = std::filesystem;
using core::fixed;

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
  if (spec.weight) options.weight = *spec.weight;
  if (spec.solver) options.solver_choice = *spec.solver;
  planner::validate(options, spec.source);
  return options;
}

namespace {

// The spec's scenario as a route, bounded for the spec's vehicle when it has one.
scenarios::Route route_for(const PlanSpec& spec) {
  scenarios::Scenario scenario = scenarios::load_scenario(spec.scenario);
  if (spec.vehicle) scenario.vehicle_width = spec.vehicle->body_width;
  return scenarios::Route(std::move(scenario));
}

}  // namespace

// The solver the options choose: Ipopt, or calmride's own with Ipopt behind it.
// One per plan: the structure cache of calmride's serves every step of a run.
class ChosenSolver {
 public:
  explicit ChosenSolver(planner::SolverChoice choice) : choice_(choice) {}
  const planner::NlpSolver& get() const {
    return choice_ == planner::SolverChoice::calmride ? static_cast<const planner::NlpSolver&>(own_then_ipopt_) : ipopt_;
  }

 private:
  planner::SolverChoice choice_;
  planner::IpoptSolver ipopt_;
  planner::InteriorPointSolver own_;
  planner::FallbackSolver own_then_ipopt_{own_, ipopt_};
};

// The scenario reference a plan records: absolute paths, so its route reloads from anywhere.
std::string recorded_source(const std::string& scenario) {
  scenarios::ScenarioRef ref = scenarios::parse_scenario_ref(scenario);
  if (!scenarios::is_builtin(ref.name_or_path)) ref.name_or_path = fs::absolute(ref.name_or_path).string();
  return scenarios::to_string(ref);
}

planner::Plan plan(const PlanSpec& spec, const Progress& progress) {
  const scenarios::Route route = route_for(spec);
  const planner::PlannerOptions options = planner_options(spec, route);
  planner::PlanRequest request = spec.request;
  request.source = spec.source;
  const ChosenSolver solver(options.solver_choice);
  planner::Plan plan = planner::plan_route(route, options, request, solver.get(), progress);
  plan.scenario_source = recorded_source(spec.scenario);
  return plan;
}

planner::DerivativeReport check_derivatives(const PlanSpec& spec) {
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
  if (plan.scenario_source.empty()) throw InputError(where, "scenario_source", "", "needed to reload the route's lane bounds");
  const scenarios::ScenarioRef ref = scenarios::parse_scenario_ref(plan.scenario_source);
  if (!scenarios::is_builtin(ref.name_or_path) && !std::filesystem::exists(ref.name_or_path))
    throw InputError(where, "scenario_source", plan.scenario_source, "names no built-in scenario and no file (was the scenario moved?)");
  return scenarios::Route(scenarios::load_scenario(ref));
}

PlanOnRoute load_plan(const output::RunDirectory& dir) {
  planner::Plan plan = dir.read_plan();
  scenarios::Route route = route_of(plan, dir.summary_json().string());
  return {std::move(plan), std::move(route)};
}

namespace {

// The closed loop's options for a route: its surface under the car when it has one.
tracking::SimOptions simulation_on(const scenarios::Route& route) {
  tracking::SimOptions sim;
  if (!route.flat()) sim.surface = std::make_shared<const scenarios::RoadSurface>(route);
  return sim;
}

// The verdict on a tracked plan, with the sickness comparison the spec asks for.
tracking::FeasibilityReport verdict(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec, const tracking::SimLog& log) {
  tracking::FeasibilityReport report = tracking::analyse(plan, route, spec.vehicle, log, spec.thresholds);
  if (spec.sickness) report.sickness = tracking::compare_sickness(plan, log, *spec.sickness, spec.sickness_laps);
  report.controller = tracking::to_string(spec.controller);
  report.model = vehicle::to_string(spec.model);
  return report;
}

}  // namespace

TrackResult track(const planner::Plan& plan, const scenarios::Route& route, const TrackSpec& spec) {
  TrackResult r;
  r.log = tracking::simulate(plan, spec.vehicle, spec.model, spec.controller, spec.gains, simulation_on(route));
  r.report = verdict(plan, route, spec, r.log);
  return r;
}

DriveResult drive(const DriveSpec& spec, const Progress& progress) {
  const scenarios::Route route = route_for(spec.plan);
  const planner::PlannerOptions options = planner_options(spec.plan, route);
  planner::RecedingOptions rh = planner::receding_options_from(spec.plan.request.preview_time, spec.plan.request.sampling_time, spec.plan.source);
  rh.warm_start = spec.plan.request.warm_start;
  const ChosenSolver solver(options.solver_choice);
  const TrackSpec& car = spec.track;
  const tracking::SimOptions sim = simulation_on(route);
  const scenarios::Polyline lane = scenarios::centre_line(route);

  std::unique_ptr<tracking::ClosedLoop> loop;
  std::size_t hint = 0;
  const tracking::EstimationErrors& est = spec.estimation;
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector2d position_at_step = planner::initial_previous_point(route);
  const planner::IntervalExecutor execute = [&](const planner::Plan& horizon, double t, double t_next, bool last) {
    if (!loop) {
      loop = std::make_unique<tracking::ClosedLoop>(horizon, car.vehicle, car.model, car.controller, car.gains, sim);
      position_at_step = {horizon.rows.front().x, horizon.rows.front().y};
    }
    loop->follow(horizon, last);
    planner::ExecutedInterval e;
    e.stopped = !loop->run_until(last ? std::numeric_limits<double>::infinity() : t_next) && !loop->log().completed();
    if (last || e.stopped) return e;
    // The car's state as estimated: the log row `latency` before now, with biases and seeded noise.
    const std::vector<tracking::LogRow>& rows = loop->log().rows;
    const double seen = t_next - est.latency;
    std::size_t k_seen = rows.size() - 1;
    while (k_seen > 0 && rows[k_seen].t > seen + 1e-9) --k_seen;
    // Without latency the car as it is now (the log's last row is one log interval old).
    const vehicle::State& now = loop->state();
    const bool current = est.latency <= 0.0;
    const double x = current ? now.position.x() : rows[k_seen].x, y = current ? now.position.y() : rows[k_seen].y;
    const double heading = current ? now.heading : rows[k_seen].heading, speed = current ? now.speed : rows[k_seen].v;
    const Eigen::Vector2d cog(x + est.position_bias_x + est.position_noise * normal(rng), y + est.position_bias_y + est.position_noise * normal(rng));
    const scenarios::PathErrors where = lane.errors_near(cog, heading, hint, 10, 60);
    hint = where.segment;
    e.reached.s = where.along, e.reached.offset = where.lateral;
    e.reached.speed = speed + est.speed_bias + est.speed_noise * normal(rng);
    e.reached.previous_point = position_at_step;
    position_at_step = cog;
    // Mean measured accelerations over the step (seen `latency` late): the log's 100 Hz rows.
    int n = 0;
    for (std::size_t k = k_seen + 1; k-- > 0 && rows[k].t > t - est.latency + 1e-9; ++n) {
      e.ax += rows[k].ax + est.accel_bias + est.accel_noise * normal(rng);
      e.ay += rows[k].ay + est.accel_bias + est.accel_noise * normal(rng);
    }
    if (n) e.ax /= n, e.ay /= n;
    if (progress) progress("t = " + fixed(t_next, 1) + " s, s = " + fixed(e.reached.s, 1) + " m of " + fixed(route.length(), 0));
    return e;
  };
  DriveResult r;
  r.executed = planner::plan_receding_in_loop(route, options, rh, solver.get(), execute, {spec.deadline_ms}, r.replans);
  r.executed.scenario_source = recorded_source(spec.plan.scenario);
  r.tracked.log = loop->finish();
  r.tracked.report = verdict(r.executed, route, car, r.tracked.log);
  return r;
}

nlohmann::json replan_statistics(const std::vector<planner::ReplanRecord>& replans) {
  std::vector<double> latency, jumps_offset, jumps_speed;
  int fallbacks = 0, misses = 0;
  for (const planner::ReplanRecord& r : replans) {
    latency.push_back(r.latency_ms);
    jumps_offset.push_back(std::abs(r.jump_offset)), jumps_speed.push_back(std::abs(r.jump_speed));
    fallbacks += r.fallback, misses += r.deadline_miss;
  }
  auto sorted = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v; };
  const auto rank = core::nearest_rank;
  auto mean = [](const std::vector<double>& v) { double m = 0.0; for (double x : v) m += x; return v.empty() ? 0.0 : m / static_cast<double>(v.size()); };
  const std::vector<double> l = sorted(latency), jo = sorted(jumps_offset), js = sorted(jumps_speed);
  return {{"replans", replans.size()},
          {"latency_ms", {{"median", rank(l, 0.5)}, {"p90", rank(l, 0.9)}, {"p99", rank(l, 0.99)}, {"max", l.empty() ? 0.0 : l.back()}}},
          {"deadline_misses", misses},
          {"fallbacks", fallbacks},
          {"plan_jump", {{"offset_mean_m", mean(jo)}, {"offset_max_m", jo.empty() ? 0.0 : jo.back()},
                         {"speed_mean_mps", mean(js)}, {"speed_max_mps", js.empty() ? 0.0 : js.back()}}}};
}

void write_drive(const output::RunDirectory& dir, const DriveResult& r, const DriveSpec& spec) {
  dir.write_plan(r.executed);
  dir.write_tracking(r.tracked.log, r.tracked.report, spec.track.vehicle);
  std::string csv = "t,latency_ms,status,fallback,deadline_miss,s,offset,speed,jump_offset,jump_speed\n";
  for (const planner::ReplanRecord& p : r.replans)
    csv += core::fixed(p.t, 3) + "," + core::fixed(p.latency_ms, 3) + "," + p.status + "," + (p.fallback ? "1" : "0") + "," +
           (p.deadline_miss ? "1" : "0") + "," + core::fixed(p.s, 3) + "," + core::fixed(p.offset, 4) + "," + core::fixed(p.speed, 4) + "," +
           core::fixed(p.jump_offset, 4) + "," + core::fixed(p.jump_speed, 4) + "\n";
  output::write_file_atomic(dir.path() / "replans.csv", csv);
  nlohmann::json summary = read_json_file(dir.summary_json().string());
  summary["drive"] = replan_statistics(r.replans);
  summary["drive"]["deadline_ms"] = spec.deadline_ms > 0.0 ? spec.deadline_ms : spec.plan.request.sampling_time * 1000.0;
  summary["drive"]["comfort"] = {{"d_ms", {{"planned", r.tracked.report.d_ms.planned}, {"achieved", r.tracked.report.d_ms.achieved}}},
                                 {"d_ma", {{"planned", r.tracked.report.d_ma.planned}, {"achieved", r.tracked.report.d_ma.achieved}}}};
  output::write_json_atomic(dir.summary_json(), summary);
}

std::string brief_report(const DriveResult& r) {
  const nlohmann::json st = replan_statistics(r.replans);
  return "drive         " + std::to_string(r.replans.size()) + " re-plans, latency median " + fixed(st["latency_ms"]["median"].get<double>(), 2) +
         " ms, p99 " + fixed(st["latency_ms"]["p99"].get<double>(), 2) + " ms; " + std::to_string(st["deadline_misses"].get<int>()) +
         " deadline misses, " + std::to_string(st["fallbacks"].get<int>()) + " fallbacks; plan jump mean " +
         fixed(st["plan_jump"]["offset_mean_m"].get<double>(), 3) + " m, max " + fixed(st["plan_jump"]["offset_max_m"].get<double>(), 3) + " m\n";
}

RunOutcome run(const RunSteps& steps, const output::RunDirectory& dir, const Progress& progress,
               const std::function<void(int, int)>& frame_progress) {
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
  std::string s = "plan          " + plan.scenario + ", objective " + planner::to_string(plan.objective) + ", mode " + plan.mode + "\n" +
                  "solver        " + (plan.solver.name.empty() ? "" : plan.solver.name + ": ") + plan.solver.status + ", " + std::to_string(plan.solver.iterations) + " iterations, " +
                  fixed(plan.solver.solve_time_s, 3) + " s over " + std::to_string(plan.solver.solves) + " solve(s)\n" +
                  "weight W      " + number_text(plan.weight) + "\n";
  if (plan.receding) {
    const planner::RecedingReport& r = *plan.receding;
    s += "receding      Tp " + number_text(r.preview_time) + " s, Ts " + number_text(r.sampling_time) + " s, Np " +
         std::to_string(r.horizon) + ": " + std::to_string(r.steps) + " steps, " + std::to_string(r.fallbacks) +
         " fallbacks" + (r.solver_fallbacks ? " (" + std::to_string(r.solver_fallbacks) + " steps solved by Ipopt)" : std::string()) +
         ", step solve median " + fixed(r.step_ms_median, 2) + " ms, p99 " + fixed(r.step_ms_p99, 2) + " ms, max " +
         fixed(r.step_ms_max, 2) + " ms, real-time margin Ts/p99 " + fixed(r.realtime_margin(), 1) + "\n";
  }
  s += "travel time   " + fixed(m.travel_time, 2) + " s\n" +
       "D_MS          " + fixed(m.d_ms, 3) + " m^2/s^3 (motion " + fixed(m.d_ms_motion, 3) + ", tail " + fixed(m.d_ms_tail, 3) +
       "), MSDV " + fixed(m.msdv, 3) + " m/s^1.5\n" +
       "D_MA          " + fixed(m.d_ma, 3) + " m^2/s^3\n" +
       "MSDV ISO Wf   " + fixed(m.msdv_iso_wf, 3) + " m/s^1.5\n" +
       "peak accel.   ax " + fixed(m.peak_ax, 2) + ", ay " + fixed(m.peak_ay, 2) + ", combined " + fixed(m.peak_a, 2) + " m/s^2\n" +
       "written       " + dir.plan_csv().string() + ", " + dir.summary_json().string() + "\n";
  return s;
}

std::string brief_report(const TrackResult& result, const output::RunDirectory& dir) {
  const tracking::SimLog& log = result.log;
  const tracking::FeasibilityReport& report = result.report;
  std::string s = "tracked       " + report.controller + " on the " + report.model + " model: " + log.stop_text() + " at t = " +
                  fixed(log.stop_time, 2) + " s (" + fixed(log.stop_time / std::max(log.wall_time_s, 1e-9), 0) + "x real time)\n" +
                  "errors        lateral RMS " + fixed(report.rms_lateral_error, 3) + " m, max " + fixed(report.max_lateral_error, 3) +
                  " m; speed RMS " + fixed(report.rms_speed_error, 3) + " m/s; heading RMS " + fixed(report.rms_heading_error, 4) + " rad\n" +
                  "comfort       D_MS planned " + fixed(report.d_ms.planned, 2) + ", achieved " + fixed(report.d_ms.achieved, 2) +
                  "; D_MA planned " + fixed(report.d_ma.planned, 2) + ", achieved " + fixed(report.d_ma.achieved, 2) + "\n" +
                  "verdict       " + (report.feasible ? "feasible" : "infeasible") + "\n";
  if (const auto& m = report.sickness)
    s += "sickness      MSI (" + std::string(planner::to_string(m->options.model)) + ") after the drive planned " +
         fixed(m->msi_drive.planned, 3) + " %, achieved " + fixed(m->msi_drive.achieved, 3) + " %; after " +
         std::to_string(m->laps) + " laps planned " + fixed(m->msi_laps.planned, 2) + " %, achieved " +
         fixed(m->msi_laps.achieved, 2) + " %\n";
  for (const std::string& reason : report.reasons) s += "              - " + reason + "\n";
  for (const std::string& warning : report.warnings) s += "warning       " + warning + "\n";
  s += "written       " + dir.achieved_csv().string() + ", " + dir.wheels_csv().string() + ", " + dir.feasibility_json().string() +
       ", " + dir.vehicle_json().string() + "\n";
  return s;
}

std::string brief_report(const render::VideoStats& stats, const render::VideoOptions& o) {
  std::string s = "rendered      " + std::to_string(stats.frames) + (stats.frames == 1 ? " frame " : " frames ") + std::to_string(o.width) + "x" + std::to_string(o.height) +
                  " in " + fixed(stats.total_s, 1) + " s (" + fixed(stats.frames / stats.total_s, 1) + " fps, " + render::to_string(stats.backend) + "; scene " +
                  fixed(stats.scene_s, 1) + " s, overlay " + fixed(stats.overlay_s, 1) + " s, handing to the encoder " +
                  fixed(stats.encode_s, 1) + " s)\n";
  if (!o.mp4.empty()) s += "written       " + o.mp4.string() + "\n";
  if (!o.frames_dir.empty()) s += "written       " + o.frames_dir.string() + "/frame_*.png\n";
  return s;
}

std::filesystem::path plot(const std::filesystem::path& run_dir, const std::vector<std::filesystem::path>& compare,
                           const std::string& format, const std::filesystem::path& out) {
  if (format != "png" && format != "svg" && format != "pdf") throw InputError("plot request", "format", format, "expected png, svg or pdf");
  std::vector<std::filesystem::path> seen{std::filesystem::weakly_canonical(run_dir)};
  for (const std::filesystem::path& dir : compare) {
    if (std::find(seen.begin(), seen.end(), std::filesystem::weakly_canonical(dir)) != seen.end())
      throw InputError("plot request", "compare", dir.string(), "is already in the figure (a run compared with itself)");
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

Evaluation evaluate(const std::filesystem::path& log_file, const std::string& scenario, const std::filesystem::path& out,
                    const std::filesystem::path& compare) {
  const scenarios::Route route(scenarios::load_scenario(scenario));
  const drives::DriveLog log = drives::read_drive_log(log_file.string(), route);
  Evaluation e{drives::reconstruct(log, route), {}, route.scenario().name};
  const drives::Reconstruction& r = e.reconstruction;
  output::check_output_directory(out);
  e.summary = drives::summary_json(r, route.scenario().name, log_file.string());
  // The comparison reads (and can reject) the sweep directory: before anything is written.
  if (!compare.empty()) e.summary["planners"] = sweep::compare_drive(compare, r.t_end - r.t_start, r.metrics.d_ms, r.metrics.d_ma, out);
  output::FileSet files;
  files.add(out / "reconstructed.csv", drives::reconstruction_table(r).text());
  files.add_json(out / "summary.json", e.summary);
  files.commit();
  render::write_fusion_figure(log, r, out / "figure_fusion.png");
  return e;
}

}  // namespace calmride::app
