#include "calmride/tracking/disturbances.hpp"

#include "calmride/core/json_fields.hpp"

namespace calmride::tracking {

EstimationErrors disturbances_from_json(const nlohmann::json& document, const std::string& source) {
  EstimationErrors e;
  core::read_fields(document, source, e);
  return e;
}

EstimationErrors read_disturbances(const std::string& path) { return disturbances_from_json(read_json_file(path), path); }

}  // namespace calmride::tracking
