#include "calmride/planner/options.hpp"
#include "calmride/planner/weight_search.hpp"

#include "internal/names.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>

namespace calmride::planner {

Objective parse_objective(const std::string& text, const std::string& source) {
  return core::parse_enum(objective_names, text, source, "objective");
}

const char* to_string(SolverChoice choice) { return core::enum_name(solver_choice_names, choice); }

SolverChoice parse_solver_choice(const std::string& text, const std::string& source) {
  return core::parse_enum(solver_choice_names, text, source, "solver.name");
}

double jerk_weight_of(const PlannerOptions& o) {
  return o.jerk_weight.value_or(o.kinematics == KinematicsModel::continuous ? kDefaultJerkWeight : 0.0);
}

void apply_options_json(const nlohmann::json& document, const std::string& source, PlannerOptions& o) {
  core::read_fields(document, source, o);
  validate(o, source);
}

void validate(const PlannerOptions& o, const std::string& source) {
  validate(o.comfort, source);
  core::validate_fields(o, source);
  // The range the target-time search covers (weight_search.hpp): beyond it the time
  // term swamps the comfort terms and no solver converges (1e300 ran to its iteration limit).
  if (!(o.weight >= kMinWeight && o.weight <= kMaxWeight))
    throw InputError(source, "weight", number_text(o.weight),
                     "must be within [" + number_text(kMinWeight) + ", " + number_text(kMaxWeight) + "]");
}

}  // namespace calmride::planner
