#pragma once
// Files a scenario refers to: an OpenDRIVE road next to a JSON scenario, or
// the companion file of a built-in scenario.
#include "calmride/scenarios/opendrive.hpp"

#include <string>

namespace calmride::scenarios::internal {

// `file` relative to the scenario `source` (a path, or "<built-in NAME>").
opendrive::Network network_for(const std::string& file, const std::string& source);

}  // namespace calmride::scenarios::internal
