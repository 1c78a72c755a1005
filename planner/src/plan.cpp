#include "calmride/planner/plan.hpp"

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

output::CsvTable plan_table(const Plan& plan) {
  output::CsvTable table({"k", "s", "t", "x", "y", "heading", "offset", "v", "ax", "ay", "ax_w", "ay_w", "curvature", "dt"});
  for (const PlanRow& r : plan.rows)
    table.add_row({double(r.k), r.s, r.t, r.x, r.y, r.heading, r.offset, r.v, r.ax, r.ay, r.ax_w, r.ay_w, r.curvature, r.dt});
  return table;
}

nlohmann::json plan_summary(const Plan& plan) {
  const ComfortMetrics& m = plan.metrics;
  nlohmann::json j = {
      {"scenario", plan.scenario},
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

}  // namespace calmride::planner
