#include "calmride/tracking/gains.hpp"

#include "calmride/core/enum_names.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <type_traits>

namespace calmride::tracking {

Controller parse_controller(const std::string& text, const std::string& source) {
  return core::parse_enum(controller_names, text, source, "controller");
}

const char* to_string(Controller c) { return core::enum_name(controller_names, c); }

void validate(const Gains& g, const std::string& source) {
  core::validate_fields(g, source);
  // Finite but absurd gains overflow the LQR's Riccati iteration or the commands.
  visit_fields(g, [&](const std::string& name, const auto& value, auto...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, double>)
      if (value > 1e6) throw InputError(source, name, number_text(value), "is implausibly large (at most 1e6)");
  });
  if (g.mpc.horizon > 200)  // each control step solves a QP of this many commands
    throw InputError(source, "mpc.horizon", std::to_string(g.mpc.horizon), "at most 200 steps");
  // Timing: the controllers act between one physics step (1 ms) and 0.1 s; the MPC predicts in
  // steps of 5 ms to 1 s (its model is exact over a step, its commands held).
  if (!(g.control_dt >= 1e-3 && g.control_dt <= 0.1))
    throw InputError(source, "control_dt", number_text(g.control_dt),
                     "expected a control period within [0.001, 0.1] s");
  if (!(g.mpc.dt >= 5e-3 && g.mpc.dt <= 1.0))
    throw InputError(source, "mpc.dt", number_text(g.mpc.dt), "expected a prediction step within [0.005, 1] s");
}

Gains gains_from_json(const nlohmann::json& object, const std::string& source) {
  Gains g;
  core::read_fields(object, source, g);
  validate(g, source);  // the plausibility limits too, naming the source
  return g;
}

Gains read_gains(const std::string& path) { return gains_from_json(read_json_file(path), path); }

nlohmann::json to_json(const Gains& g) { return core::fields_json(g); }

}  // namespace calmride::tracking
