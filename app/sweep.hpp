#pragma once
// Parameter sweeps: a config expands into runs (cartesian product or an
// explicit list); runs execute in child processes (--jobs), each writing its
// result atomically, so a sweep is resumable and a failing or crashing run is
// recorded without stopping the rest. --shard I/N picks a deterministic subset
// for batch schedulers; merge joins shard directories. docs/STUDIES.md.
#include "calmride/core/enum_names.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/planner/problem.hpp"
#include "calmride/tracking/gains.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace calmride::app::sweep {

// How a run plans: one integral NLP, receding horizon, or the RH planner in the loop (always tracked).
enum class RunMode { integral, rh, drive };
inline constexpr std::array<core::EnumName<RunMode>, 3> run_mode_names{
    {{"integral", RunMode::integral}, {"rh", RunMode::rh}, {"drive", RunMode::drive}}};

struct RunSpec {
  std::string scenario = "a12-exit";  // a scenario reference (name or file, OpenDRIVE selection)
  planner::Objective objective = planner::Objective::ms;
  RunMode mode = RunMode::integral;
  double tp = 0.0, ts = 0.0;  // rh and drive only
  std::optional<double> weight, target_time;
  std::optional<tracking::Controller> controller;  // none: plan only
  vehicle::Model model = vehicle::Model::tire;     // with a controller
  std::string vehicle = "nominal";
  std::optional<planner::SolverChoice> solver;  // none: the planner options' (and not part of the id)
  // Planner options (the --options object: kinematics, comfort, constraints, ...); empty: none (not part of the id).
  nlohmann::json planner = nlohmann::json::object();
  nlohmann::json vehicle_overrides = nlohmann::json::object();  // VehicleParams fields
  // mode "drive" (the RH planner in the loop, always tracked): its disturbances
  // (named, as --disturbances' object), the noise seed and the solve deadline (0: Ts).
  std::string disturbances_name = "none";
  nlohmann::json disturbances = nlohmann::json::object();
  std::uint64_t seed = 1;
  double deadline_ms = 0.0;
  int order = 0;  // position in the config's expansion: results.csv's row order (not part of the id)

  nlohmann::json to_json() const;
  std::string id() const;  // 16 hex digits of a hash of to_json(): the same inputs, the same id
};

// At most kMaxRuns runs (a grid is counted before it is expanded; a longer list is refused too).
inline constexpr int kMaxRuns = 100000;
std::vector<RunSpec> expand(const nlohmann::json& config, const std::string& source);

struct Shard {
  int index = 0, count = 1;  // I/N with 0 <= I < N
};
Shard parse_shard(const std::string& text, const std::string& source);                    // "I/N", else InputError
std::vector<RunSpec> select_shard(const std::vector<RunSpec>& runs, const Shard& shard);  // run k goes to shard k % N

// One run in this process: plan, and track when a controller is given.
// Never throws for a failing run: the result says "status": "failed" and why.
// With a `plan_dir` the plan is kept there too (plan.csv, summary.json).
nlohmann::json execute_run(const RunSpec& run, const std::filesystem::path& plan_dir = {});

struct SweepSummary {
  int total = 0, skipped = 0, done = 0, failed = 0;
  double wall_s = 0.0;
};
// Executes the runs without a result under out/runs/ID/, `jobs` at a time,
// then writes out/results.csv and out/sweep.json (the ids this sweep expects).
// keep_plans: each run's plan stays in out/runs/ID/ (its result's "plan_dir").
SweepSummary run_sweep(const std::vector<RunSpec>& runs, const std::filesystem::path& out, int jobs,
                       const std::function<void(const std::string&)>& progress, bool keep_plans = false);

// The results table of a sweep directory, one row per run result found.
std::vector<nlohmann::json> read_results(const std::filesystem::path& dir);
void write_results_csv(const std::vector<nlohmann::json>& results, const std::filesystem::path& path);

struct MergeReport {
  int runs = 0;
  std::vector<std::string> missing, duplicates;  // ids
};
// Joins shard directories into out/results.csv; missing = expected by some
// shard's sweep.json but without a result; duplicates = results in several shards.
MergeReport merge(const std::vector<std::filesystem::path>& dirs, const std::filesystem::path& out);

}  // namespace calmride::app::sweep
