#pragma once
// feasibility.json's world blocks (road_users, road, goal, start), for to_json.
#include "calmride/tracking/feasibility.hpp"

#include <nlohmann/json.hpp>

namespace calmride::tracking {
void add_world(nlohmann::json& out, const WorldVerdict& world);
}
