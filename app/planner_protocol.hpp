#pragma once
// The messages of the external-planner protocol, version 1 (docs/PROTOCOL.md):
// what calmride sends (start, plan requests, end) and what it accepts back (a
// plan in station or timed form), independent of how the lines travel.
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/vehicle/vehicle_params.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace calmride::app::protocol {

inline constexpr int version = 1;

// The car as the planner is told it is (estimated, at the request's time).
struct CarState {
  double t = 0.0;                // s, simulation time
  double x = 0.0, y = 0.0;       // m, world
  double heading = 0.0;          // rad, the body's yaw
  double course = 0.0;           // rad, the direction of travel (heading plus the body's slip angle)
  double v = 0.0;                // m/s
  double ax = 0.0, ay = 0.0;     // m/s^2, chassis frame, mean over the last re-plan period
  double yaw_rate = 0.0;         // rad/s
  double s = 0.0, offset = 0.0;  // m, projected on the lane centre (offset + left)
};

nlohmann::json start_message(const std::string& scenario, const vehicle::VehicleParams& vehicle, double replan_period_s,
                             double preview_s);
// The stations from the car's on (the one at or behind it first), covering at
// least preview_s seconds at each station's v_max, or to the route end.
std::string plan_request_line(long seq, const CarState& car, const scenarios::Route& route, double preview_s,
                              double deadline_s);
nlohmann::json plan_request(long seq, const CarState& car, const scenarios::Route& route, double preview_s,
                            double deadline_s);  // the line, parsed
nlohmann::json end_message();

// Whether a line answers `start`: {"type": "ready"}; the reason otherwise.
std::optional<std::string> ready_error(const std::string& line);

// An answer turned into a plan (absolute times), or why it cannot be used.
struct Answer {
  std::optional<planner::Plan> plan;
  std::string error;  // "malformed JSON: ...", "wrong schema: ...", "stale" (another request's seq)
  bool stale() const { return error == "stale"; }
};
// Station form: offsets and speeds at stations from the car's on, timed by
// calmride's kinematics. Timed form: points (t, x, y, v), projected on the lane
// centre; their times must agree with those kinematics (0.1 s + 5 %).
Answer parse_answer(const std::string& line, long seq, const CarState& car, const scenarios::Route& route,
                    const scenarios::Polyline& lane);

}  // namespace calmride::app::protocol
