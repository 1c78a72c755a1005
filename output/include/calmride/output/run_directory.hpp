#pragma once
// A run directory: its layout and the formats of every file in it, read and
// written in one place (README "Outputs"):
//   plan.csv, summary.json              the plan (from plan)
//   achieved.csv, wheels.csv,           the closed loop (from track), and
//   feasibility.json, vehicle.json      the vehicle that was driven
//   route.csv, route.json               the route's stations and what they are (from route)
//   replans.csv, plans/                 a drive's re-plans and (kept) plans (from drive)
//   lane.csv, trajectory.json           another planner's trajectory: its own lane, what projecting it found
// Every file is written atomically; readers name the file, row and column of
// anything wrong.
#include "calmride/core/csv.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/plan.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/tracking/feasibility.hpp"
#include "calmride/vehicle/vehicle_params.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>

namespace calmride::output {

// What a drive (the planner in the loop) leaves: the waypoints it drove, the
// closed loop, every re-plan and, when kept, every plan followed.
struct DriveRecord {
  const planner::Plan& executed;
  const tracking::SimLog& log;
  const tracking::FeasibilityReport& report;
  const vehicle::VehicleParams& vehicle;
  const std::vector<planner::ReplanRecord>& replans;
  const std::vector<planner::Plan>& plans;  // empty: not kept
  double deadline_ms = 0.0;                 // the deadline the drive applied
};

// What `track --trajectory` leaves: the lane through the trajectory's points (when it
// drives its own), the plan made of it, what projecting it found, the closed loop.
struct TrajectoryRecord {
  const std::string& lane_csv;  // lane.csv's text; empty: the trajectory drove a scenario's lane
  const planner::Plan& plan;
  const nlohmann::json& trajectory;  // trajectory.json
  const tracking::SimLog& log;
  const tracking::FeasibilityReport& report;
  const vehicle::VehicleParams& vehicle;
};

class RunDirectory {
 public:
  explicit RunDirectory(std::filesystem::path dir) : dir_(std::move(dir)) {}
  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path plan_csv() const { return dir_ / "plan.csv"; }
  std::filesystem::path summary_json() const { return dir_ / "summary.json"; }
  std::filesystem::path achieved_csv() const { return dir_ / "achieved.csv"; }
  std::filesystem::path wheels_csv() const { return dir_ / "wheels.csv"; }
  std::filesystem::path feasibility_json() const { return dir_ / "feasibility.json"; }
  std::filesystem::path vehicle_json() const { return dir_ / "vehicle.json"; }
  std::filesystem::path route_csv() const { return dir_ / "route.csv"; }
  std::filesystem::path route_json() const { return dir_ / "route.json"; }
  std::filesystem::path plans_dir() const { return dir_ / "plans"; }  // a drive's every plan (--keep-plans)
  std::filesystem::path replans_csv() const { return dir_ / "replans.csv"; }
  std::filesystem::path lane_csv() const { return dir_ / "lane.csv"; }
  std::filesystem::path trajectory_json() const { return dir_ / "trajectory.json"; }

  // route.csv: the stations with their bounds; route.json: scenario, source, length,
  // stations and the map frame (null unless the road file places its frame).
  void write_route(const scenarios::Route& route) const;

  // plan.csv and summary.json.
  void write_plan(const planner::Plan& plan) const;
  // The plan's rows, and its scenario, objective, mode and weight from
  // summary.json; metrics are re-evaluated from the rows with `comfort`.
  planner::Plan read_plan(const planner::ComfortSettings& comfort = {}) const;
  // plans/NNNN.csv (as plan.csv, absolute times) and plans/index.csv (plan, t_start, rows).
  void write_plans(const std::vector<planner::Plan>& plans) const;
  std::vector<planner::Plan> read_plans() const;     // rows only; empty without plans/
  static std::string plan_file_name(std::size_t k);  // "0042.csv"

  // achieved.csv, wheels.csv, feasibility.json and vehicle.json; with
  // `plan_from` (another directory, the plan tracked) also a byte copy of its
  // plan.csv and summary.json, so this directory is a whole run of its own.
  // All in one unit: either every file changes or none.
  void write_tracking(const tracking::SimLog& log, const tracking::FeasibilityReport& report,
                      const vehicle::VehicleParams& vehicle, const RunDirectory* plan_from = nullptr) const;
  bool tracked() const;               // achieved.csv is present
  tracking::SimLog read_log() const;  // achieved.csv (and wheels.csv when present)
  // The vehicle that was driven; nullopt for runs tracked before vehicle.json existed.
  std::optional<vehicle::VehicleParams> read_vehicle() const;

  // A drive's directory, in one unit: plan.csv and summary.json (the re-plan
  // statistics, deadline and planned/achieved comfort under "drive"), the
  // tracking files, replans.csv, and plans/ when kept.
  void write_drive(const DriveRecord& drive) const;
  // A trajectory's run, in one unit: lane.csv (when given), plan.csv, summary.json,
  // trajectory.json and the tracking files.
  void write_trajectory_run(const TrajectoryRecord& run) const;

 private:
  // The stage_ functions add a write_ function's files to `files`, for a caller
  // that commits them with others as one unit (the directories must exist).
  void stage_plan(FileSet& files, const planner::Plan& plan, const nlohmann::json& summary) const;
  void stage_plans(FileSet& files, const std::vector<planner::Plan>& plans) const;
  void stage_tracking(FileSet& files, const tracking::SimLog& log, const tracking::FeasibilityReport& report,
                      const vehicle::VehicleParams& vehicle, const RunDirectory* plan_from = nullptr) const;

  std::filesystem::path dir_;
};

// The tables and the summary as written (also for determinism checks, and the
// Python module's arrays).
std::vector<std::string> route_columns();
core::CsvTable route_table(const scenarios::Route& route);
core::CsvTable plan_table(const planner::Plan& plan);
nlohmann::json plan_summary(const planner::Plan& plan);
core::CsvTable achieved_table(const tracking::SimLog& log);
core::CsvTable wheels_table(const tracking::SimLog& log);
// summary.json's "drive" statistics: re-plans, latency quantiles, deadline misses, fallbacks, plan jumps.
nlohmann::json replan_statistics(const std::vector<planner::ReplanRecord>& replans);
std::string replans_csv_text(const std::vector<planner::ReplanRecord>& replans);

}  // namespace calmride::output
