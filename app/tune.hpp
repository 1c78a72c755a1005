#pragma once
// Controller tuning: search a controller's gains with the closed-loop
// simulation (grid or Nelder-Mead), subject to a feasible verdict, optionally
// over vehicle variations (worst case). The defaults are always evaluated first.
#include "calmride/core/enum_names.hpp"
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/tracking/closed_loop.hpp"

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace calmride::app::sweep {

struct TuneParam {
  std::string name;  // a gains key, e.g. "stanley.gain"
  double min = 0.0, max = 1.0;
  int steps = 5;  // grid points
};

enum class TuneMethod { nelder_mead, grid };
inline constexpr std::array<core::EnumName<TuneMethod>, 2> tune_method_names{
    {{"nelder-mead", TuneMethod::nelder_mead}, {"grid", TuneMethod::grid}}};
// What tuning minimises: the closed loop's tracking errors, or |D_MS achieved / planned - 1|.
enum class TuneMetric { rms_lat_error, max_lat_error, rms_speed_error, d_ms_gap };
inline constexpr std::array<core::EnumName<TuneMetric>, 4> tune_metric_names{
    {{"rms_lat_error", TuneMetric::rms_lat_error},
     {"max_lat_error", TuneMetric::max_lat_error},
     {"rms_speed_error", TuneMetric::rms_speed_error},
     {"d_ms_gap", TuneMetric::d_ms_gap}}};

struct TuneOptions {
  tracking::Controller controller = tracking::Controller::stanley;
  vehicle::Model model = vehicle::Model::tire;
  std::vector<TuneParam> space;  // empty: the controller's default space
  TuneMethod method = TuneMethod::nelder_mead;
  TuneMetric metric = TuneMetric::rms_lat_error;
  bool robust = false;                  // worst case over mass +-15%, mu 0.6-1.0, CoG height +-10%
  int max_evaluations = 40;             // Nelder-Mead
  std::string source = "tune options";  // names these options in messages
};

std::vector<TuneParam> default_space(tracking::Controller controller);
std::vector<TuneParam> read_space(const std::string& path);  // {"params": [{"name", "min", "max", "steps"}]}

struct TuneEvaluation {
  std::vector<double> values;
  double metric = 0.0;  // worst case when robust
  bool feasible = false;
};

struct TuneResult {
  std::vector<TuneEvaluation> evaluations;  // [0] is the defaults
  std::size_t best = 0;                     // feasible with the lowest metric (the defaults if none is better)
  tracking::Gains best_gains;
};

TuneResult tune(const planner::Plan& plan, const scenarios::Route& route, const TuneOptions& options,
                const std::function<void(const std::string&)>& progress = {});

// DIR/gains.json (the best), DIR/tune.csv (every evaluation) and
// DIR/figure_tune.png (the metric per evaluation and over the first gain).
void write_tune_outputs(const TuneResult& result, const std::vector<TuneParam>& space, const TuneOptions& options,
                        const std::filesystem::path& dir, const std::string& title);

}  // namespace calmride::app::sweep
