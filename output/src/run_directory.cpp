#include "calmride/output/run_directory.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/text.hpp"
#include "calmride/output/files.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

namespace calmride::output {
using planner::ComfortMetrics;
using planner::ComfortSettings;
using planner::Objective;
using planner::Plan;
using planner::PlanRow;
using planner::RecedingReport;
using planner::ReplanRecord;
using tracking::LogRow;
using tracking::SimLog;

namespace {

// plan.csv: k, then these PlanRow fields, in this order.
const std::vector<std::pair<const char*, double PlanRow::*>>& plan_fields() {
  static const std::vector<std::pair<const char*, double PlanRow::*>> fields = {{"s", &PlanRow::s},
                                                                                {"t", &PlanRow::t},
                                                                                {"x", &PlanRow::x},
                                                                                {"y", &PlanRow::y},
                                                                                {"heading", &PlanRow::heading},
                                                                                {"offset", &PlanRow::offset},
                                                                                {"v", &PlanRow::v},
                                                                                {"ax", &PlanRow::ax},
                                                                                {"ay", &PlanRow::ay},
                                                                                {"ax_w", &PlanRow::ax_w},
                                                                                {"ay_w", &PlanRow::ay_w},
                                                                                {"curvature", &PlanRow::curvature},
                                                                                {"dt", &PlanRow::dt}};
  return fields;
}

std::vector<std::string> plan_columns() {
  std::vector<std::string> columns{"k"};
  for (const auto& [name, member] : plan_fields()) columns.push_back(name);
  return columns;
}

// achieved.csv: these LogRow fields, in this order.
const std::vector<std::pair<const char*, double LogRow::*>>& achieved_fields() {
  static const std::vector<std::pair<const char*, double LogRow::*>> fields = {
      {"t", &LogRow::t},
      {"x", &LogRow::x},
      {"y", &LogRow::y},
      {"z", &LogRow::z},
      {"heading", &LogRow::heading},
      {"roll", &LogRow::roll},
      {"pitch", &LogRow::pitch},
      {"v", &LogRow::v},
      {"ax", &LogRow::ax},
      {"ay", &LogRow::ay},
      {"yaw_rate", &LogRow::yaw_rate},
      {"steer", &LogRow::steer},
      {"drive_force", &LogRow::drive_force},
      {"brake_force", &LogRow::brake_force},
      {"lat_error", &LogRow::lat_error},
      {"heading_error", &LogRow::heading_error},
      {"speed_error", &LogRow::speed_error},
      {"friction_use", &LogRow::friction_use},
      {"az", &LogRow::az}};
  return fields;
}

std::vector<std::string> achieved_columns() {
  std::vector<std::string> columns;
  for (const auto& [name, member] : achieved_fields()) columns.push_back(name);
  return columns;
}

// wheels.csv: t, then per wheel (fl, fr, rl, rr) these nine values.
std::vector<std::string> wheels_columns() {
  std::vector<std::string> columns{"t"};
  for (const char* w : {"fl", "fr", "rl", "rr"})
    for (const char* f : {"x", "y", "z", "qw", "qx", "qy", "qz", "load", "friction_use"})
      columns.push_back(std::string(w) + "_" + f);
  return columns;
}

}  // namespace

core::CsvTable plan_table(const Plan& plan) {
  core::CsvTable table(plan_columns());
  for (const PlanRow& r : plan.rows) {
    std::vector<double> values{double(r.k)};
    for (const auto& [name, member] : plan_fields()) values.push_back(r.*member);
    table.add_row(values);
  }
  return table;
}

nlohmann::json plan_summary(const Plan& plan) {
  const ComfortMetrics& m = plan.metrics;
  nlohmann::json j = {
      {"scenario", plan.scenario},
      {"scenario_source", plan.scenario_source},
      {"objective", to_string(plan.objective)},
      {"kinematics", to_string(plan.kinematics)},
      {"jerk_weight", plan.jerk_weight},
      {"mode", to_string(plan.mode)},
      {"weight", plan.weight},
      {"travel_time_s", m.travel_time},
      {"d_ms_motion", m.d_ms_motion},
      {"d_ms_tail", m.d_ms_tail},
      {"stations", plan.rows.size()},
      {"solver",
       {{"status", plan.solver.status},
        {"success", plan.solver.success},
        {"message", plan.solver.message},
        {"iterations", plan.solver.iterations},
        {"solve_time_s", plan.solver.solve_time_s},
        {"objective", plan.solver.objective},
        {"solves", plan.solver.solves},
        {"name", plan.solver.name}}},
  };
  if (!plan.world_source.empty()) j["world_source"] = plan.world_source, j["world_t0_s"] = plan.world_t0;
  if (!plan.warnings.empty()) j["warnings"] = plan.warnings;
  j.update(metrics_json(m));
  j["target_time_s"] = plan.target_time ? nlohmann::json(*plan.target_time) : nlohmann::json(nullptr);
  if (plan.receding) {
    const RecedingReport& r = *plan.receding;
    j["rh"] = {{"tp_s", r.preview_time},
               {"ts_s", r.sampling_time},
               {"np", r.horizon},
               {"steps", r.steps},
               {"fallbacks", r.fallbacks},
               {"fallback_steps", r.fallback_steps},
               {"solver_fallbacks", r.solver_fallbacks},
               {"warm_start", r.warm_start},
               {"iterations_total", r.iterations_total},
               {"step_solve_ms",
                {{"median", r.step_ms_median}, {"p90", r.step_ms_p90}, {"p99", r.step_ms_p99}, {"max", r.step_ms_max}}},
               {"realtime_margin", r.realtime_margin()}};
  }
  return j;
}

namespace {

// The rows of a plan table (plan.csv, plans/NNNN.csv), checked row by row.
Plan read_plan_rows(const std::filesystem::path& csv_path) {
  const core::NumericCsv csv = core::read_numeric_csv(csv_path, plan_columns());
  Plan plan;
  const std::size_t ck = csv.index("k");
  std::vector<std::size_t> columns;
  for (const auto& [name, member] : plan_fields()) columns.push_back(csv.index(name));
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::vector<double>& v = csv.rows[i];
    PlanRow r;
    r.k = static_cast<int>(v[ck]);
    for (std::size_t c = 0; c < columns.size(); ++c) r.*plan_fields()[c].second = v[columns[c]];
    const std::string row = "row " + std::to_string(csv.lines[i]);
    if (!plan.rows.empty() && !(r.t > plan.rows.back().t))
      throw InputError(csv_path.string(), row + ", column t", number_text(r.t),
                       "time must increase from row to row (previous " + number_text(plan.rows.back().t) + ")");
    if (!(r.v > 0.0))
      throw InputError(csv_path.string(), row + ", column v", number_text(r.v), "speed must be positive");
    if (std::abs(r.x) > core::kMaxCoordinate || std::abs(r.y) > core::kMaxCoordinate)
      throw InputError(csv_path.string(), row + ", columns x, y", number_text(r.x) + ", " + number_text(r.y),
                       "is implausibly far from the origin (more than 10 000 km)");
    if (!plan.rows.empty() && r.x == plan.rows.back().x && r.y == plan.rows.back().y)
      throw InputError(csv_path.string(), row + ", columns x, y", number_text(r.x) + ", " + number_text(r.y),
                       "repeats the previous waypoint");
    plan.rows.push_back(r);
  }
  if (plan.rows.size() < 2) throw InputError(csv_path.string(), "", "", "a plan needs at least two rows");
  return plan;
}

}  // namespace

Plan RunDirectory::read_plan(const ComfortSettings& comfort) const {
  const std::filesystem::path csv_path = plan_csv();
  if (!std::filesystem::exists(csv_path))
    throw InputError(csv_path.string(), "", "", "no plan here (is --plan a run directory written by calmride plan?)");
  Plan plan = read_plan_rows(csv_path);

  if (std::filesystem::exists(summary_json())) {
    // Only the fields a plan needs; wrong types are InputErrors naming the file and field.
    const nlohmann::json summary = read_json_file(summary_json().string());  // JsonFields reads it in place
    const JsonFields f(summary, summary_json().string(), "");
    plan.scenario = f.string("scenario", "");
    plan.scenario_source = f.string("scenario_source", plan.scenario);
    plan.world_source = f.string("world_source", "");
    plan.world_t0 = f.number("world_t0_s", 0.0);
    plan.objective = f.string("objective", "ms") == "ma" ? Objective::ma : Objective::ms;
    // Plans written before the field existed are the paper's polylines.
    plan.kinematics = core::parse_enum(planner::kinematics_model_names, f.string("kinematics", "paper"),
                                       summary_json().string(), "kinematics");
    plan.jerk_weight = f.number("jerk_weight", 0.0);
    plan.mode =
        core::parse_enum(planner::plan_origin_names, f.string("mode", "integral"), summary_json().string(), "mode");
    plan.weight = f.number("weight", 0.0);
  }
  plan.metrics = evaluate_comfort(plan.series(), comfort);
  return plan;
}

void RunDirectory::stage_plan(FileSet& files, const Plan& plan, const nlohmann::json& summary) const {
  files.add(plan_csv(), plan_table(plan).text());
  files.add_json(summary_json(), summary);
}

void RunDirectory::write_plan(const Plan& plan) const {
  prepare_directory(dir_);
  FileSet files;
  stage_plan(files, plan, plan_summary(plan));
  files.commit();
}

void RunDirectory::stage_plans(FileSet& files, const std::vector<Plan>& plans) const {
  core::CsvTable index({"plan", "t_start", "rows"});
  for (std::size_t k = 0; k < plans.size(); ++k) {
    files.add(plans_dir() / plan_file_name(k), plan_table(plans[k]).text());
    index.add_row({static_cast<double>(k), plans[k].rows.front().t, static_cast<double>(plans[k].rows.size())});
  }
  files.add(plans_dir() / "index.csv", index.text());
}

void RunDirectory::write_plans(const std::vector<Plan>& plans) const {
  prepare_directory(plans_dir());
  FileSet files;
  stage_plans(files, plans);
  files.commit();
}

std::string RunDirectory::plan_file_name(std::size_t k) {
  std::string digits = std::to_string(k);
  return std::string(digits.size() < 4 ? 4 - digits.size() : 0, '0') + digits + ".csv";
}

std::vector<Plan> RunDirectory::read_plans() const {
  std::vector<Plan> plans;
  if (!std::filesystem::exists(plans_dir() / "index.csv")) return plans;
  const core::NumericCsv index = core::read_numeric_csv(plans_dir() / "index.csv", {"plan", "t_start", "rows"});
  for (std::size_t k = 0; k < index.rows.size(); ++k) plans.push_back(read_plan_rows(plans_dir() / plan_file_name(k)));
  return plans;
}

core::CsvTable achieved_table(const SimLog& log) {
  core::CsvTable t(achieved_columns());
  for (const LogRow& r : log.rows) {
    std::vector<double> values;
    for (const auto& [name, member] : achieved_fields()) values.push_back(r.*member);
    t.add_row(values);
  }
  return t;
}

core::CsvTable wheels_table(const SimLog& log) {
  core::CsvTable t(wheels_columns());
  for (const LogRow& r : log.rows) {
    std::vector<double> v{r.t};
    for (const auto& w : r.wheels)
      v.insert(v.end(), {w.position.x(), w.position.y(), w.position.z(), w.orientation.w(), w.orientation.x(),
                         w.orientation.y(), w.orientation.z(), w.normal_load, w.friction_use});
    t.add_row(v);
  }
  return t;
}

bool RunDirectory::tracked() const { return std::filesystem::exists(achieved_csv()); }

SimLog RunDirectory::read_log() const {
  std::vector<std::string> names = achieved_columns();
  names.pop_back();  // az: logs written before it existed get it from z
  SimLog log;
  const core::NumericCsv a = core::read_numeric_csv(achieved_csv(), names);
  std::vector<std::size_t> c;
  for (const std::string& name : names) c.push_back(a.index(name));
  const std::optional<std::size_t> az = a.find("az");
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    LogRow r;
    for (std::size_t i = 0; i < c.size(); ++i) r.*achieved_fields()[i].second = a.rows[k][c[i]];
    if (az) r.az = a.rows[k][*az];
    if (!log.rows.empty() && !(r.t > log.rows.back().t))
      throw InputError(achieved_csv().string(), "row " + std::to_string(a.lines[k]) + ", column t", number_text(r.t),
                       "time must increase from row to row");
    log.rows.push_back(r);
  }
  if (!az)  // second differences of the height
    for (std::size_t k = 1; k + 1 < log.rows.size(); ++k) {
      const LogRow &p = log.rows[k - 1], &q = log.rows[k], &n = log.rows[k + 1];
      log.rows[k].az = ((n.z - q.z) / (n.t - q.t) - (q.z - p.z) / (q.t - p.t)) / (0.5 * (n.t - p.t));
    }
  if (std::filesystem::exists(wheels_csv())) {
    const core::NumericCsv w = core::read_numeric_csv(wheels_csv(), wheels_columns());
    if (w.rows.size() != log.rows.size())
      throw InputError(wheels_csv().string(), "rows", std::to_string(w.rows.size()),
                       "must match achieved.csv (" + std::to_string(log.rows.size()) + " rows)");
    for (std::size_t k = 0; k < w.rows.size(); ++k)
      for (std::size_t i = 0; i < 4; ++i) {
        const double* q = &w.rows[k][1 + 9 * i];
        vehicle::WheelState& ws = log.rows[k].wheels[i];
        ws.position = {q[0], q[1], q[2]};
        ws.orientation = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized();
        ws.normal_load = q[7];
        ws.friction_use = q[8];
        ws.in_contact = q[7] > 0.0;
      }
  }
  if (log.rows.empty()) throw InputError(achieved_csv().string(), "", "", "no rows");
  log.stop_reason = tracking::StopReason::read_from_file;
  log.stop_detail = dir_.string();
  log.stop_time = log.rows.back().t;
  return log;
}

void RunDirectory::write_tracking(const SimLog& log, const tracking::FeasibilityReport& report,
                                  const vehicle::VehicleParams& vehicle, const RunDirectory* plan_from) const {
  prepare_directory(dir_);
  FileSet files;
  stage_tracking(files, log, report, vehicle, plan_from);
  files.commit();
}

void RunDirectory::stage_tracking(FileSet& files, const SimLog& log, const tracking::FeasibilityReport& report,
                                  const vehicle::VehicleParams& vehicle, const RunDirectory* plan_from) const {
  if (plan_from && !std::filesystem::equivalent(plan_from->path(), dir_))
    for (const auto& [from, to] :
         {std::pair{plan_from->plan_csv(), plan_csv()}, std::pair{plan_from->summary_json(), summary_json()}}) {
      std::ifstream in(from, std::ios::binary);
      std::ostringstream text;
      text << in.rdbuf();
      if (!in) throw OutputError(from.string() + ": cannot be read to copy it into " + dir_.string());
      files.add(to, text.str());
    }
  files.add(achieved_csv(), achieved_table(log).text());
  files.add(wheels_csv(), wheels_table(log).text());
  files.add_json(feasibility_json(), tracking::to_json(report));
  files.add_json(vehicle_json(), vehicle::to_json(vehicle));
}

std::optional<vehicle::VehicleParams> RunDirectory::read_vehicle() const {
  if (!std::filesystem::exists(vehicle_json())) return std::nullopt;
  return vehicle::read_vehicle_params(vehicle_json().string());
}

std::vector<std::string> route_columns() {
  return {"s", "x", "y", "heading", "curvature", "y_min", "y_max", "v_min", "v_max"};
}

core::CsvTable route_table(const scenarios::Route& route) {
  core::CsvTable table(route_columns());
  for (const scenarios::Station& st : route.stations())
    table.add_row({st.s, st.centre.x, st.centre.y, st.centre.heading, st.centre.curvature, st.y_min, st.y_max, st.v_min,
                   st.v_max});
  return table;
}

nlohmann::json pose_json(const scenarios::Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"heading", p.heading}}; }

// What route.csv's coordinates are: the scenario's frame, and for an OpenDRIVE file
// with a header offset or geoReference, that frame's place in the georeferenced one.
nlohmann::json route_summary(const scenarios::Route& route) {
  const scenarios::Scenario& sc = route.scenario();
  nlohmann::json j = {{"scenario", sc.name},
                      {"source", sc.source},
                      {"description", sc.description},
                      {"length_m", route.length()},
                      {"stations", route.stations().size()},
                      {"map_frame", nullptr}};
  if (const auto& frame = sc.map_frame) {
    const auto pose_at = [&](double s) {
      const scenarios::CentrePoint c = route.at(s);
      return scenarios::Pose2{c.x, c.y, c.heading};
    };
    j["map_frame"] = {{"geo_reference", frame->geo_reference},
                      {"offset", {{"x", frame->x}, {"y", frame->y}, {"z", frame->z}, {"heading", frame->heading}}},
                      {"to_map",
                       "x_map = x cos(heading) - y sin(heading) + offset.x, y_map = x sin(heading) + y cos(heading) + "
                       "offset.y, z_map = z + offset.z"},
                      {"start", pose_json(frame->to_map(pose_at(0.0)))},
                      {"end", pose_json(frame->to_map(pose_at(route.length())))}};
  }
  return j;
}

void RunDirectory::write_route(const scenarios::Route& route) const {
  prepare_directory(dir_);
  FileSet files;
  files.add(route_csv(), route_table(route).text());
  files.add_json(route_json(), route_summary(route));
  files.commit();
}

nlohmann::json replan_statistics(const std::vector<ReplanRecord>& replans) {
  std::vector<double> latency, jumps_offset, jumps_speed;
  int fallbacks = 0, misses = 0;
  for (const ReplanRecord& r : replans) {
    latency.push_back(r.latency_ms);
    jumps_offset.push_back(std::abs(r.jump_offset)), jumps_speed.push_back(std::abs(r.jump_speed));
    fallbacks += r.fallback, misses += r.deadline_miss;
  }
  auto sorted = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto rank = core::nearest_rank;
  auto mean = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x;
    return v.empty() ? 0.0 : m / static_cast<double>(v.size());
  };
  const std::vector<double> l = sorted(latency), jo = sorted(jumps_offset), js = sorted(jumps_speed);
  return {
      {"replans", replans.size()},
      {"latency_ms",
       {{"median", rank(l, 0.5)}, {"p90", rank(l, 0.9)}, {"p99", rank(l, 0.99)}, {"max", l.empty() ? 0.0 : l.back()}}},
      {"deadline_misses", misses},
      {"fallbacks", fallbacks},
      {"plan_jump",
       {{"offset_mean_m", mean(jo)},
        {"offset_max_m", jo.empty() ? 0.0 : jo.back()},
        {"speed_mean_mps", mean(js)},
        {"speed_max_mps", js.empty() ? 0.0 : js.back()}}}};
}

std::string replans_csv_text(const std::vector<ReplanRecord>& replans) {
  using core::fixed;
  std::string csv = "t,latency_ms,status,fallback,deadline_miss,s,offset,speed,jump_offset,jump_speed,reason\n";
  for (const ReplanRecord& p : replans)
    csv += fixed(p.t, 3) + "," + fixed(p.latency_ms, 3) + "," + p.status + "," + (p.fallback ? "1" : "0") + "," +
           (p.deadline_miss ? "1" : "0") + "," + fixed(p.s, 3) + "," + fixed(p.offset, 4) + "," + fixed(p.speed, 4) +
           "," + fixed(p.jump_offset, 4) + "," + fixed(p.jump_speed, 4) + "," + core::one_line(p.reason) + "\n";
  return csv;
}

void RunDirectory::write_trajectory_run(const TrajectoryRecord& r) const {
  prepare_directory(dir_);
  FileSet files;
  if (!r.lane_csv.empty()) files.add(lane_csv(), r.lane_csv);
  stage_plan(files, r.plan, plan_summary(r.plan));
  files.add_json(trajectory_json(), r.trajectory);
  stage_tracking(files, r.log, r.report, r.vehicle);
  files.commit();
}

void RunDirectory::write_drive(const DriveRecord& d) const {
  prepare_directory(dir_);
  if (!d.plans.empty()) prepare_directory(plans_dir());
  FileSet files;
  nlohmann::json summary = plan_summary(d.executed);
  summary["drive"] = replan_statistics(d.replans);
  summary["drive"]["deadline_ms"] = d.deadline_ms;
  summary["drive"]["comfort"] = {{"d_ms", {{"planned", d.report.d_ms.planned}, {"achieved", d.report.d_ms.achieved}}},
                                 {"d_ma", {{"planned", d.report.d_ma.planned}, {"achieved", d.report.d_ma.achieved}}}};
  stage_plan(files, d.executed, summary);
  stage_tracking(files, d.log, d.report, d.vehicle);
  files.add(replans_csv(), replans_csv_text(d.replans));
  if (!d.plans.empty()) stage_plans(files, d.plans);
  files.commit();
}

}  // namespace calmride::output
