#pragma once
// Planner options: a plain struct with defaults, read from JSON (a scenario's
// "planner" object or an --options file) and validated field by field.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/nlp.hpp"
#include "calmride/planner/problem.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace calmride::planner {

// Where the plan must end, laterally. Default: on the lane centre, heading along the lane.
struct EndConditions {
  bool fix_offset = true;     // false: the final offset is free
  double offset = 0.0;        // m, + left of the lane centre, when fixed
  bool align_heading = true;  // the last segment runs along the lane (its two end offsets equal)
};

// Which NLP solver plans: Ipopt (the reference) or calmride's own structured
// interior-point solver (planner/solver), which falls back to Ipopt on a failed solve.
enum class SolverChoice { ipopt, calmride };
inline constexpr std::array<core::EnumName<SolverChoice>, 2> solver_choice_names{
    {{"ipopt", SolverChoice::ipopt}, {"calmride", SolverChoice::calmride}}};
const char* to_string(SolverChoice choice);
SolverChoice parse_solver_choice(const std::string& text, const std::string& source);  // else InputError

// The jerk term's weight with continuous kinematics unless set (s^2): the knee of
// the study in docs/PLANNER.md (bench/hf_weight_study). The paper's formulation has none.
inline constexpr double kDefaultJerkWeight = 0.03;

struct PlannerOptions {
  Objective objective = Objective::ms;
  // "kinematics": "continuous" (default: drivable as planned) | "paper" (the paper's formulation, for reproduction)
  KinematicsModel kinematics = KinematicsModel::continuous;
  SolverChoice solver_choice = SolverChoice::calmride;  // "solver": {"name": ...}; Ipopt behind it as the fallback
  double weight = 1.0;                                  // W on travel time
  ComfortSettings comfort;
  SolverOptions solver;
  double target_time_tolerance = 0.05;  // s, for --target-time
  EndConditions end;
  PlanConstraints constraints;        // off by default (the paper's problem)
  std::optional<double> jerk_weight;  // "constraints.jerk_weight", s^2; unset: jerk_weight_of's default
};

// The jerk term's weight that plans use: as set, else kDefaultJerkWeight with
// continuous kinematics and 0 with the paper's.
double jerk_weight_of(const PlannerOptions& options);

// The fields an options file may set (objective and weight come from the request).
template <class Self, class Visitor, core::FieldsOf<Self, PlannerOptions> = 0>
void visit_fields(Self& o, Visitor&& v) {
  using core::Rule;
  visit_fields(o.comfort, v);
  v("kinematics", o.kinematics, kinematics_model_names);
  v("solver.name", o.solver_choice, solver_choice_names);
  v("solver.max_iterations", o.solver.max_iterations, Rule::positive);
  v("solver.tolerance", o.solver.tolerance, Rule::positive);
  v("solver.max_cpu_time", o.solver.max_cpu_time, Rule::positive);
  v("target_time_tolerance", o.target_time_tolerance, Rule::positive);
  v("end.fix_offset", o.end.fix_offset);
  v("end.offset", o.end.offset, Rule::finite);
  v("end.align_heading", o.end.align_heading);
  v("constraints.max_accel", o.constraints.max_accel, Rule::non_negative);
  v("constraints.max_ax", o.constraints.max_ax, Rule::non_negative);
  v("constraints.max_ay", o.constraints.max_ay, Rule::non_negative);
  v("constraints.jerk_weight", o.jerk_weight, Rule::non_negative);
}

// Applies {"comfort": {...}, "solver": {"name": "ipopt" | "calmride", ...}, "target_time_tolerance": s, "end": {...}}
// onto `options`; unknown keys and bad values are InputErrors naming `source`.
void apply_options_json(const nlohmann::json& document, const std::string& source, PlannerOptions& options);
void validate(const PlannerOptions& options, const std::string& source);
Objective parse_objective(const std::string& text, const std::string& source);  // "ms" | "ma", else InputError

}  // namespace calmride::planner
