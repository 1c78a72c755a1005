#include "calmride/planner/plan.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/output/files.hpp"

#include <cmath>

namespace calmride::planner {

AccelerationSeries Plan::series() const {
  AccelerationSeries s;
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
    s.dt.push_back(rows[k].dt);
    s.ax.push_back(rows[k].ax);
    s.ay.push_back(rows[k].ay);
  }
  return s;
}

core::CsvTable plan_table(const Plan& plan) {
  core::CsvTable table({"k", "s", "t", "x", "y", "heading", "offset", "v", "ax", "ay", "ax_w", "ay_w", "curvature", "dt"});
  for (const PlanRow& r : plan.rows)
    table.add_row({double(r.k), r.s, r.t, r.x, r.y, r.heading, r.offset, r.v, r.ax, r.ay, r.ax_w, r.ay_w, r.curvature, r.dt});
  return table;
}

nlohmann::json plan_summary(const Plan& plan) {
  const ComfortMetrics& m = plan.metrics;
  nlohmann::json j = {
      {"scenario", plan.scenario},
      {"scenario_source", plan.scenario_source},
      {"objective", to_string(plan.objective)},
      {"mode", plan.mode},
      {"weight", plan.weight},
      {"travel_time_s", m.travel_time},
      {"d_ms", m.d_ms},
      {"d_ms_motion", m.d_ms_motion},
      {"d_ms_tail", m.d_ms_tail},
      {"d_ma", m.d_ma},
      {"msdv", m.msdv},
      {"msdv_iso_wf", m.msdv_iso_wf},
      {"peak_ax", m.peak_ax},
      {"peak_ay", m.peak_ay},
      {"peak_a", m.peak_a},
      {"stations", plan.rows.size()},
      {"solver",
       {{"status", plan.solver.status},
        {"success", plan.solver.success},
        {"message", plan.solver.message},
        {"iterations", plan.solver.iterations},
        {"solve_time_s", plan.solver.solve_time_s},
        {"objective", plan.solver.objective},
        {"solves", plan.solver.solves}}},
  };
  j["target_time_s"] = plan.target_time ? nlohmann::json(*plan.target_time) : nlohmann::json(nullptr);
  if (plan.receding) {
    const RecedingReport& r = *plan.receding;
    j["rh"] = {{"tp_s", r.preview_time},
               {"ts_s", r.sampling_time},
               {"np", r.horizon},
               {"steps", r.steps},
               {"fallbacks", r.fallbacks},
               {"fallback_steps", r.fallback_steps},
               {"warm_start", r.warm_start},
               {"iterations_total", r.iterations_total},
               {"step_solve_ms", {{"median", r.step_ms_median}, {"p90", r.step_ms_p90}, {"p99", r.step_ms_p99}, {"max", r.step_ms_max}}},
               {"realtime_margin", r.realtime_margin()}};
  }
  return j;
}

void write_plan(const std::filesystem::path& dir, const Plan& plan) {
  output::prepare_directory(dir);
  output::write_file_atomic(dir / "plan.csv", plan_table(plan).text());
  output::write_json_atomic(dir / "summary.json", plan_summary(plan));
}

Plan read_plan(const std::filesystem::path& dir, const ComfortSettings& comfort) {
  const std::filesystem::path csv_path = dir / "plan.csv";
  if (!std::filesystem::exists(csv_path))
    throw InputError(csv_path.string(), "", "", "no plan here (is --plan a run directory written by calmride plan?)");
  const core::NumericCsv csv =
      core::read_numeric_csv(csv_path, {"k", "s", "t", "x", "y", "heading", "offset", "v", "ax", "ay", "ax_w", "ay_w", "curvature", "dt"});
  Plan plan;
  const auto col = [&](const char* name) { return csv.index(name); };
  const std::size_t ck = col("k"), cs = col("s"), ct = col("t"), cx = col("x"), cy = col("y"), ch = col("heading"),
                    co = col("offset"), cv = col("v"), cax = col("ax"), cay = col("ay"), caxw = col("ax_w"), cayw = col("ay_w"),
                    cc = col("curvature"), cdt = col("dt");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::vector<double>& v = csv.rows[i];
    PlanRow r;
    r.k = static_cast<int>(v[ck]);
    r.s = v[cs], r.t = v[ct], r.x = v[cx], r.y = v[cy], r.heading = v[ch], r.offset = v[co], r.v = v[cv];
    r.ax = v[cax], r.ay = v[cay], r.ax_w = v[caxw], r.ay_w = v[cayw], r.curvature = v[cc], r.dt = v[cdt];
    const std::string row = "row " + std::to_string(i + 2);
    if (!plan.rows.empty() && !(r.t > plan.rows.back().t))
      throw InputError(csv_path.string(), row + ", column t", number_text(r.t),
                       "time must increase from row to row (previous " + number_text(plan.rows.back().t) + ")");
    if (!(r.v > 0.0)) throw InputError(csv_path.string(), row + ", column v", number_text(r.v), "speed must be positive");
    plan.rows.push_back(r);
  }
  if (plan.rows.size() < 2) throw InputError(csv_path.string(), "", "", "a plan needs at least two rows");

  const std::filesystem::path summary_path = dir / "summary.json";
  if (std::filesystem::exists(summary_path)) {
    const nlohmann::json j = read_json_file(summary_path.string());
    if (j.is_object()) {
      plan.scenario = j.value("scenario", "");
      plan.scenario_source = j.value("scenario_source", plan.scenario);
      plan.objective = j.value("objective", "ms") == "ma" ? Objective::ma : Objective::ms;
      plan.mode = j.value("mode", "integral");
      plan.weight = j.value("weight", 0.0);
    }
  }
  plan.metrics = evaluate_comfort(plan.series(), comfort);
  return plan;
}

}  // namespace calmride::planner
