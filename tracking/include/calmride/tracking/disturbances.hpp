#pragma once
// What the planner in the loop does not know exactly (calmride drive): errors
// of the state estimate it re-plans from. A JSON file `{"estimation": {...}}`
// with these keys, all optional, none active by default (docs/TRACKING.md).
#include "calmride/core/fields.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace calmride::tracking {

struct EstimationErrors {
  // Standard deviations of white Gaussian noise on each estimate (seeded).
  double position_noise = 0.0;  // m, each of world x and y
  double heading_noise = 0.0;   // rad
  double speed_noise = 0.0;     // m/s
  double accel_noise = 0.0;     // m/s^2, each 100 Hz sample of a_x and a_y (averaged over the step)
  // Constant offsets.
  double position_bias_x = 0.0, position_bias_y = 0.0;  // m, world
  double heading_bias = 0.0;    // rad
  double speed_bias = 0.0;      // m/s
  double accel_bias = 0.0;      // m/s^2, on a_x and a_y
  double latency = 0.0;         // s: the estimate describes the car this long before the re-plan
};
template <class Self, class Visitor, core::FieldsOf<Self, EstimationErrors> = 0>
void visit_fields(Self& e, Visitor&& v) {
  using core::Rule;
  v("estimation.position_noise", e.position_noise, Rule::non_negative);
  v("estimation.heading_noise", e.heading_noise, Rule::non_negative);
  v("estimation.speed_noise", e.speed_noise, Rule::non_negative);
  v("estimation.accel_noise", e.accel_noise, Rule::non_negative);
  v("estimation.position_bias_x", e.position_bias_x, Rule::finite);
  v("estimation.position_bias_y", e.position_bias_y, Rule::finite);
  v("estimation.heading_bias", e.heading_bias, Rule::finite);
  v("estimation.speed_bias", e.speed_bias, Rule::finite);
  v("estimation.accel_bias", e.accel_bias, Rule::finite);
  v("estimation.latency", e.latency, Rule::non_negative);
}

// InputError naming the file, field and value (unknown keys too).
EstimationErrors read_disturbances(const std::string& path);
EstimationErrors disturbances_from_json(const nlohmann::json& document, const std::string& source);

}  // namespace calmride::tracking
