#include "calmride/tracking/disturbances.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::tracking {

namespace {

// 0 outside [0, 1], rising and falling as (1 - cos 2 pi u) / 2 inside.
double gust_shape(double u) { return u <= 0.0 || u >= 1.0 ? 0.0 : 0.5 * (1.0 - std::cos(2.0 * core::kPi * u)); }

void require_range(const JsonFields& f, const std::string& from, double a, const std::string& to, double b) {
  if (a < 0.0) f.fail(from, number_text(a), "must not be negative");
  if (!(b > a)) f.fail(to, number_text(b), "must be greater than " + from + " = " + number_text(a));
}

}  // namespace

namespace {
// Errors a state estimate can have and still describe a car on a road: beyond these
// the drive is not a drive (a 1e160 m bias gave the solver a non-finite state).
void check_plausible(const EstimationErrors& e, const JsonFields& f) {
  const struct {
    const char* key;
    double value, limit;
    const char* unit;
  } limits[] = {
      {"position_noise", e.position_noise, 100.0, "m"},    {"heading_noise", e.heading_noise, 3.15, "rad"},
      {"speed_noise", e.speed_noise, 50.0, "m/s"},         {"accel_noise", e.accel_noise, 100.0, "m/s^2"},
      {"position_bias_x", e.position_bias_x, 1000.0, "m"}, {"position_bias_y", e.position_bias_y, 1000.0, "m"},
      {"heading_bias", e.heading_bias, 3.15, "rad"},       {"speed_bias", e.speed_bias, 50.0, "m/s"},
      {"accel_bias", e.accel_bias, 100.0, "m/s^2"},        {"latency", e.latency, 1.0, "s"}};
  for (const auto& l : limits)
    if (std::abs(l.value) > l.limit)
      f.fail(l.key, number_text(l.value),
             "must be within +-" + number_text(l.limit) + " " + l.unit + " (a plausible state estimate)");
}
}  // namespace

Disturbances disturbances_from_json(const nlohmann::json& document, const std::string& source) {
  if (!document.is_object())
    throw InputError(source, "", json_excerpt(document), "expected a JSON object of disturbances (docs/TRACKING.md)");
  Disturbances d;
  const JsonFields top(document, source, "");
  if (const nlohmann::json* estimation = top.raw("estimation")) {
    core::read_fields(nlohmann::json{{"estimation", *estimation}}, source, d.estimation);
    check_plausible(d.estimation, top.object("estimation"));
  }
  if (top.has("friction_patches"))
    for (std::size_t k = 0; k < top.array("friction_patches").size(); ++k) {
      const JsonFields e = top.element(top.array("friction_patches"), k, "friction_patches");
      FrictionPatch p{e.number("s_start"), e.number("s_end"), e.number("mu")};
      e.reject_unknown_keys();
      require_range(e, "s_start", p.s_start, "s_end", p.s_end);
      if (!(p.friction > 0.0 && p.friction <= 2.0))
        e.fail("mu", number_text(p.friction), "expected a friction coefficient in (0, 2]");
      d.friction_patches.push_back(p);
    }
  if (top.has("wind_gusts"))
    for (std::size_t k = 0; k < top.array("wind_gusts").size(); ++k) {
      const JsonFields e = top.element(top.array("wind_gusts"), k, "wind_gusts");
      WindGust g;
      g.force = e.number("force_n");
      g.t_start = e.optional_number("t_start"), g.duration = e.optional_number("duration");
      g.s_start = e.optional_number("s_start"), g.s_end = e.optional_number("s_end");
      e.reject_unknown_keys();
      const bool timed = g.t_start || g.duration, placed = g.s_start || g.s_end;
      if (timed == placed) e.fail("t_start", "", "give either t_start and duration (s) or s_start and s_end (m)");
      if (timed && !(g.t_start && g.duration))
        e.fail(g.t_start ? "duration" : "t_start", "",
               "required with " + std::string(g.t_start ? "t_start" : "duration"));
      if (placed && !(g.s_start && g.s_end))
        e.fail(g.s_start ? "s_end" : "s_start", "", "required with " + std::string(g.s_start ? "s_start" : "s_end"));
      if (timed) {
        if (*g.t_start < 0.0) e.fail("t_start", number_text(*g.t_start), "must not be negative");
        if (!(*g.duration > 0.0)) e.fail("duration", number_text(*g.duration), "must be positive");
      } else {
        require_range(e, "s_start", *g.s_start, "s_end", *g.s_end);
      }
      if (std::abs(g.force) > 1e5) e.fail("force_n", number_text(g.force), "must be within +-100000 N");
      d.wind_gusts.push_back(g);
    }
  if (top.has("actuators")) {
    const JsonFields a = top.object("actuators");
    d.steer_dead_time = a.optional_number("steer_dead_time"), d.drive_dead_time = a.optional_number("drive_dead_time");
    a.reject_unknown_keys();
    for (const auto& [key, value] :
         {std::pair{"steer_dead_time", d.steer_dead_time}, std::pair{"drive_dead_time", d.drive_dead_time}})
      if (value && !(*value >= 0.0 && *value <= 1.0))
        a.fail(key, number_text(*value), "expected a dead time within [0, 1] s");
  }
  if (top.has("speed_limits"))
    for (std::size_t k = 0; k < top.array("speed_limits").size(); ++k) {
      const JsonFields e = top.element(top.array("speed_limits"), k, "speed_limits");
      SpeedLimitChange c{e.number("s_start"), e.number("s_end"), e.number("v_max_kmh") / 3.6,
                         e.optional_number("revealed_m")};
      e.reject_unknown_keys();
      require_range(e, "s_start", c.s_start, "s_end", c.s_end);
      if (!(c.v_max >= 1.0)) e.fail("v_max_kmh", number_text(c.v_max * 3.6), "must be at least 3.6 km/h");
      if (c.revealed_m && *c.revealed_m < 0.0) e.fail("revealed_m", number_text(*c.revealed_m), "must not be negative");
      d.speed_limits.push_back(c);
    }
  top.reject_unknown_keys();
  std::stable_sort(d.speed_limits.begin(), d.speed_limits.end(),
                   [](const SpeedLimitChange& a, const SpeedLimitChange& b) { return a.s_start < b.s_start; });
  return d;
}

Disturbances read_disturbances(const std::string& path) { return disturbances_from_json(read_json_file(path), path); }

void check_on_route(const Disturbances& d, const scenarios::Route& route, const std::string& source) {
  const auto on_route = [&](const std::string& field, double s) {
    if (s > route.length() + 1e-6)
      throw InputError(source, field, number_text(s),
                       "lies beyond the route end (" + number_text(route.length()) + " m)");
  };
  for (std::size_t k = 0; k < d.friction_patches.size(); ++k)
    on_route("friction_patches[" + std::to_string(k) + "].s_start", d.friction_patches[k].s_start);
  for (std::size_t k = 0; k < d.wind_gusts.size(); ++k)
    if (d.wind_gusts[k].s_start) on_route("wind_gusts[" + std::to_string(k) + "].s_start", *d.wind_gusts[k].s_start);
  for (std::size_t k = 0; k < d.speed_limits.size(); ++k) {
    const SpeedLimitChange& c = d.speed_limits[k];
    on_route("speed_limits[" + std::to_string(k) + "].s_start", c.s_start);
    const std::optional<double>& v_end = route.scenario().final_speed;
    if (v_end && c.s_end >= route.length() - 1e-6 && c.v_max < *v_end)
      throw InputError(source, "speed_limits[" + std::to_string(k) + "].v_max_kmh", number_text(c.v_max * 3.6),
                       "reaches the route end below its final speed (" + number_text(*v_end * 3.6) + " km/h)");
    if (c.v_max < route.v_min_at(c.s_start))
      throw InputError(
          source, "speed_limits[" + std::to_string(k) + "].v_max_kmh", number_text(c.v_max * 3.6),
          "is below the route's lower speed bound there (" + number_text(route.v_min_at(c.s_start) * 3.6) + " km/h)");
    const double v0 = route.scenario().initial_speed;
    if (c.s_start <= 0.0 && c.v_max < v0)  // the scenario is fine; this limit is what the start contradicts
      throw InputError(source, "speed_limits[" + std::to_string(k) + "].v_max_kmh", number_text(c.v_max * 3.6),
                       "applies at the start, below the scenario's initial speed (" + number_text(v0 * 3.6) + " km/h)");
  }
}

vehicle::VehicleParams with_actuators(const vehicle::VehicleParams& car, const Disturbances& d) {
  vehicle::VehicleParams p = car;
  if (d.steer_dead_time) p.steer_dead_time = *d.steer_dead_time;
  if (d.drive_dead_time) p.drive_dead_time = *d.drive_dead_time;
  return p;
}

scenarios::Route route_with_limits(const scenarios::Route& route, const std::vector<SpeedLimitChange>& changes,
                                   std::size_t revealed) {
  scenarios::Scenario s = route.scenario();
  for (std::size_t k = 0; k < std::min(revealed, changes.size()); ++k)
    s.speed_ranges.push_back(
        {changes[k].s_start, std::min(changes[k].s_end, route.length()), changes[k].v_max, std::nullopt});
  return scenarios::Route(std::move(s));
}

RoadConditions::RoadConditions(const scenarios::Route& route, const Disturbances& d, double friction)
    : lane_(scenarios::centre_line(route)), patches_(d.friction_patches), gusts_(d.wind_gusts), friction_(friction) {}

double RoadConditions::station_of(const Eigen::Vector2d& p, std::size_t& hint) const {
  const scenarios::PathErrors e = lane_.errors_near(p, 0.0, hint, 5, 40);
  hint = e.segment;
  return e.along;
}

std::array<double, 4> RoadConditions::friction(const Eigen::Vector2d& front_axle, const Eigen::Vector2d& rear_axle) {
  const auto mu_at = [&](double s) {
    double mu = friction_;
    for (const FrictionPatch& p : patches_)
      if (s >= p.s_start && s <= p.s_end) mu = p.friction;  // later patches win
    return mu;
  };
  if (patches_.empty()) return {friction_, friction_, friction_, friction_};
  const double front = mu_at(station_of(front_axle, hint_front_)), rear = mu_at(station_of(rear_axle, hint_rear_));
  return {front, front, rear, rear};
}

Eigen::Vector3d RoadConditions::wind(double t, const Eigen::Vector2d& position, double heading) {
  if (gusts_.empty()) return Eigen::Vector3d::Zero();
  const double s = station_of(position, hint_wind_);
  double lateral = 0.0;  // N, + to the car's left
  for (const WindGust& g : gusts_)
    lateral += g.force * (g.t_start ? gust_shape((t - *g.t_start) / *g.duration)
                                    : gust_shape((s - *g.s_start) / (*g.s_end - *g.s_start)));
  return {-lateral * std::sin(heading), lateral * std::cos(heading), 0.0};
}

}  // namespace calmride::tracking
