#include "calmride/planner/options.hpp"

#include "internal/names.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>

namespace calmride::planner {
namespace {

void read_band(const JsonFields& f, const std::string& key, double& low, double& high) {
  const nlohmann::json* band = f.raw(key);
  if (!band) return;
  if (!band->is_array() || band->size() != 2 || !(*band)[0].is_number() || !(*band)[1].is_number())
    f.fail(key, band->dump(), "expected [low_hz, high_hz]");
  low = (*band)[0].get<double>();
  high = (*band)[1].get<double>();
}

}  // namespace

Objective parse_objective(const std::string& text, const std::string& source) {
  return core::parse_enum(objective_names, text, source, "objective");
}

void apply_options_json(const nlohmann::json& document, const std::string& source, PlannerOptions& o) {
  const JsonFields f(document, source, "");
  if (f.has("comfort")) {
    const JsonFields c = f.object("comfort");
    read_band(c, "longitudinal_band_hz", o.comfort.longitudinal_low_hz, o.comfort.longitudinal_high_hz);
    read_band(c, "lateral_band_hz", o.comfort.lateral_low_hz, o.comfort.lateral_high_hz);
    o.comfort.tail_duration = c.number("tail_duration", o.comfort.tail_duration);
    o.comfort.tail_step = c.number("tail_step", o.comfort.tail_step);
    o.comfort.normalise_gain = c.boolean("normalise_gain", o.comfort.normalise_gain);
    c.reject_unknown_keys();
  }
  if (f.has("solver")) {
    const JsonFields s = f.object("solver");
    o.solver.max_iterations = s.integer("max_iterations", o.solver.max_iterations);
    o.solver.tolerance = s.number("tolerance", o.solver.tolerance);
    o.solver.max_cpu_time = s.number("max_cpu_time", o.solver.max_cpu_time);
    s.reject_unknown_keys();
  }
  o.target_time_tolerance = f.number("target_time_tolerance", o.target_time_tolerance);
  f.reject_unknown_keys();
  validate(o, source);
}

void validate(const PlannerOptions& o, const std::string& source) {
  validate(o.comfort, source);
  if (!(o.weight > 0.0) || !std::isfinite(o.weight))
    throw InputError(source, "weight", number_text(o.weight), "must be a positive number");
  if (o.solver.max_iterations < 1)
    throw InputError(source, "solver.max_iterations", std::to_string(o.solver.max_iterations), "must be at least 1");
  if (!(o.solver.tolerance > 0.0))
    throw InputError(source, "solver.tolerance", number_text(o.solver.tolerance), "must be positive");
  if (!(o.solver.max_cpu_time > 0.0))
    throw InputError(source, "solver.max_cpu_time", number_text(o.solver.max_cpu_time), "must be positive");
  if (!(o.target_time_tolerance > 0.0))
    throw InputError(source, "target_time_tolerance", number_text(o.target_time_tolerance), "must be positive");
}

}  // namespace calmride::planner
