#include "planner_protocol.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/planner/integral.hpp"

#include <algorithm>
#include <stdexcept>
#include <charconv>
#include <cmath>

namespace calmride::app::protocol {

namespace {

const char* const kAnswer = "planner answer";

// The waypoint before a plan's first: straight behind it along the car's heading.
Eigen::Vector2d point_behind(const CarState& car, const Eigen::Vector2d& first, double spacing) {
  return first - std::max(spacing, 0.5) * Eigen::Vector2d(std::cos(car.heading), std::sin(car.heading));
}

struct Waypoints {
  std::vector<double> s, offsets, speeds, times;  // times: the timed form's, else empty
};

// At most this many stations or points in an answer (a 16 MiB line could hold 450 000).
constexpr std::size_t kMaxAnswerEntries = 10000;

const nlohmann::json& entries(const JsonFields& answer, const char* list) {
  const nlohmann::json& a = answer.array(list);
  if (a.size() > kMaxAnswerEntries)
    answer.fail(list, std::to_string(a.size()) + " entries", "at most " + std::to_string(kMaxAnswerEntries));
  return a;
}

Waypoints station_form(const JsonFields& answer, const scenarios::Route& route) {
  Waypoints w;
  const nlohmann::json& stations = entries(answer, "stations");
  for (std::size_t k = 0; k < stations.size(); ++k) {
    const JsonFields e = answer.element(stations, k, "stations");
    w.s.push_back(e.number("s")), w.offsets.push_back(e.number("offset")), w.speeds.push_back(e.number("v"));
    e.reject_unknown_keys();
    if (w.s.back() < 0.0 || w.s.back() > route.length() + 1e-6)
      e.fail("s", number_text(w.s.back()), "is not on the route [0, " + number_text(route.length()) + "] m");
    w.s.back() = std::min(w.s.back(), route.length());
  }
  return w;
}

constexpr double kTimedStartWindow = 2.0;  // s: a timed answer's first point, around the request's time

Waypoints timed_form(const JsonFields& answer, const scenarios::Route& route, const scenarios::Polyline& lane,
                     const CarState& car) {
  Waypoints w;
  const nlohmann::json& points = entries(answer, "points");
  double along = car.s;
  Eigen::Vector2d last(car.x, car.y);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const JsonFields e = answer.element(points, k, "points");
    const double t = e.number("t"), v = e.number("v");
    const Eigen::Vector2d p(e.number("x"), e.number("y"));
    e.reject_unknown_keys();
    // Anchored to the request: the first point near its time, every point near the route
    // (1000 s in the past was an internal error; 1e154 m overflowed the search to s = 0).
    if (k == 0 && !(std::abs(t - car.t) <= kTimedStartWindow))
      e.fail("t", number_text(t),
             "is " + number_text(t - car.t) + " s from the request's time " + number_text(car.t) + " s (at most +-" +
                 number_text(kTimedStartWindow) + " s)");
    if (!((p - last).stableNorm() <= route.length() + 100.0))
      e.fail("x", number_text(p.x()) + ", " + number_text(p.y()),
             "is " + number_text((p - last).stableNorm()) + " m from the " + (k ? "previous point" : "car") +
                 ", farther than the route is long");
    // Search the lane centre from the previous point's match, as far ahead as the points are apart.
    const scenarios::PathErrors where = lane.errors_ahead(p, car.heading, along, (p - last).norm());
    if (std::abs(where.lateral) > route.lane_width_at(where.along) + scenarios::kOffRoadMargin)
      e.fail("x", number_text(p.x()) + ", " + number_text(p.y()),
             "is " + number_text(std::abs(where.lateral)) + " m from the lane centre");
    w.s.push_back(std::min(where.along, route.length())), w.offsets.push_back(where.lateral), w.speeds.push_back(v),
        w.times.push_back(t);
    along = where.along, last = p;
  }
  return w;
}

// The waypoints as a plan starting at `t0` (s); throws InputError naming the answer's field.
planner::Plan plan_of(const Waypoints& w, const JsonFields& answer, const std::string& list, const CarState& car,
                      const scenarios::Route& route, double t0) {
  if (w.s.size() < 2) answer.fail(list, std::to_string(w.s.size()) + " entries", "a plan needs at least 2");
  for (std::size_t k = 0; k < w.s.size(); ++k) {
    const std::string at = list + "[" + std::to_string(k) + "]";
    if (w.speeds[k] < 0.0 || w.speeds[k] > 100.0)
      answer.fail(at + ".v", number_text(w.speeds[k]), "expected a speed within [0, 100] m/s");
    if (std::abs(w.offsets[k]) > 50.0)
      answer.fail(at + ".offset", number_text(w.offsets[k]), "is more than 50 m from the lane centre");
    if (k == 0) continue;
    if (!(w.s[k] > w.s[k - 1] + 1e-3))
      answer.fail(at + ".s", number_text(w.s[k]), "must lie ahead of the previous entry (s increasing)");
    if (w.speeds[k] + w.speeds[k - 1] < 0.1)
      answer.fail(at + ".v", number_text(w.speeds[k]), "the plan stands still between two entries");
  }
  const double reach = std::max(car.v, 1.0) * 2.0 + 5.0;  // m: where a plan may start, around the car
  if (std::abs(w.s.front() - car.s) > reach)
    answer.fail(list + "[0].s", number_text(w.s.front()),
                "starts " + number_text(w.s.front() - car.s) + " m from the car (s = " + number_text(car.s) + " m)");
  const scenarios::CentrePoint c0 = route.at(w.s.front());
  const Eigen::Vector2d first = c0.position() + w.offsets.front() * c0.left_normal();
  planner::Plan plan = planner::plan_rows(route, w.s, w.offsets, w.speeds, point_behind(car, first, w.s[1] - w.s[0]));
  plan.mode = planner::PlanOrigin::external;
  for (planner::PlanRow& row : plan.rows) row.t += t0;
  if (!w.times.empty()) {
    for (std::size_t k = 1; k < w.times.size(); ++k) {
      const std::string at = list + "[" + std::to_string(k) + "].t";
      if (!(w.times[k] > w.times[k - 1])) answer.fail(at, number_text(w.times[k]), "times must increase");
      const double elapsed = w.times[k] - t0, disagreement = std::abs(plan.rows[k].t - w.times[k]);
      if (disagreement > 0.1 + 0.05 * elapsed)
        answer.fail(at, number_text(w.times[k]),
                    "disagrees by " + number_text(disagreement) + " s with the time the points' speeds take (" +
                        number_text(plan.rows[k].t) + " s)");
    }
  }
  return plan;
}

}  // namespace

nlohmann::json start_message(const std::string& scenario, const vehicle::VehicleParams& vehicle, double replan_period_s,
                             double preview_s) {
  return {{"type", "start"},
          {"protocol", version},
          {"scenario", scenario},
          {"vehicle", vehicle::to_json(vehicle)},
          {"replan_period_s", replan_period_s},
          {"preview_s", preview_s}};
}

namespace {

// JSON text written directly (about 3x faster than building a json object for
// the 50-100 stations of a request): shortest round-trip numbers.
class JsonWriter {
 public:
  JsonWriter& raw(const char* text) {
    out_ += text;
    return *this;
  }
  JsonWriter& key(const char* name) {
    if (!first_) out_ += ',';
    first_ = false;
    out_ += '"', out_ += name, out_ += "\":";
    return *this;
  }
  JsonWriter& number(double v) {  // JSON has no nan or inf: a caller's bug, never a message
    if (!std::isfinite(v)) throw std::logic_error("protocol: a non-finite number in a message");
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
    out_.append(buffer, end);
    return *this;
  }
  JsonWriter& open(char bracket) {
    out_ += bracket, first_ = true;
    return *this;
  }
  JsonWriter& close(char bracket) {
    out_ += bracket, first_ = false;
    return *this;
  }
  JsonWriter& comma() {
    out_ += ',', first_ = true;
    return *this;
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
  bool first_ = true;
};

}  // namespace

std::string plan_request_line(long seq, const CarState& car, const scenarios::Route& route, double preview_s,
                              double deadline_s) {
  JsonWriter w;
  w.open('{').key("type").raw("\"plan\"").key("seq").number(static_cast<double>(seq)).key("t").number(car.t);
  w.key("state").open('{');
  for (const auto& [name, value] : {std::pair{"x", car.x},
                                    {"y", car.y},
                                    {"heading", car.heading},
                                    {"course", car.course},
                                    {"v", car.v},
                                    {"ax", car.ax},
                                    {"ay", car.ay},
                                    {"yaw_rate", car.yaw_rate},
                                    {"s", car.s},
                                    {"offset", car.offset}})
    w.key(name).number(value);
  w.close('}').key("stations").open('[');
  const std::vector<scenarios::Station>& all = route.stations();
  auto k =
      std::upper_bound(all.begin(), all.end(), car.s, [](double s, const scenarios::Station& st) { return s < st.s; });
  if (k != all.begin()) --k;  // the station at or behind the car
  double time_ahead = 0.0;
  for (auto prev = k; k != all.end(); prev = k++) {
    if (k != prev) time_ahead += (k->s - prev->s) / std::max(prev->v_max, 0.1), w.comma();
    w.open('{');
    for (const auto& [name, value] : {std::pair{"s", k->s},
                                      {"x", k->centre.x},
                                      {"y", k->centre.y},
                                      {"heading", k->centre.heading},
                                      {"curvature", k->centre.curvature},
                                      {"y_min", k->y_min},
                                      {"y_max", k->y_max},
                                      {"v_min", k->v_min},
                                      {"v_max", k->v_max}})
      w.key(name).number(value);
    w.close('}');
    if (time_ahead >= preview_s) break;
  }
  w.close(']').key("route_length").number(route.length()).key("deadline_s").number(deadline_s).close('}');
  return w.take();
}

nlohmann::json plan_request(long seq, const CarState& car, const scenarios::Route& route, double preview_s,
                            double deadline_s) {
  return nlohmann::json::parse(plan_request_line(seq, car, route, preview_s, deadline_s));
}

nlohmann::json end_message() { return {{"type", "end"}}; }

std::optional<std::string> ready_error(const std::string& line) {
  try {
    const nlohmann::json doc = parse_json_text(line, "planner's answer to start");
    if (!doc.is_object() || doc.value("type", std::string()) != "ready")
      return "expected {\"type\": \"ready\"}, got " + json_excerpt(doc);
    if (doc.contains("protocol") && doc["protocol"] != version)
      return "speaks protocol " + json_excerpt(doc["protocol"]) + ", calmride " + std::to_string(version);
    return std::nullopt;
  } catch (const InputError& e) {
    return e.problem();  // "malformed JSON: ..." already
  }
}

Answer parse_answer(const std::string& line, long seq, const CarState& car, const scenarios::Route& route,
                    const scenarios::Polyline& lane) {
  Answer a;
  nlohmann::json doc;
  try {
    doc = parse_json_text(line, kAnswer);
  } catch (const InputError& e) {
    a.error = e.problem();  // "malformed JSON: ..." already
    return a;
  }
  try {
    if (!doc.is_object()) throw InputError(kAnswer, "", json_excerpt(doc), "expected a JSON object");
    const JsonFields answer(doc, kAnswer, "");
    if (answer.has("seq")) {
      const nlohmann::json& s = *answer.raw("seq");
      if (!s.is_number_integer()) answer.fail("seq", json_excerpt(s), "expected the request's integer seq");
      if (s.get<long>() != seq) {
        a.error = "stale";
        return a;
      }
    }
    if (const std::string type = answer.string("type"); type != "plan") answer.fail("type", type, "expected \"plan\"");
    answer.raw("info");  // free-form, for the planner's own logs
    const bool stations = answer.has("stations"), points = answer.has("points");
    if (stations == points)
      answer.fail(stations ? "points" : "stations", "", "give either stations (station form) or points (timed form)");
    const Waypoints w = stations ? station_form(answer, route) : timed_form(answer, route, lane, car);
    answer.reject_unknown_keys();
    a.plan = plan_of(w, answer, stations ? "stations" : "points", car, route, stations ? car.t : w.times.front());
  } catch (const InputError& e) {
    a.error =
        "wrong schema: " + (e.field().empty() ? std::string() : e.field() + " = " + e.value() + ": ") + e.problem();
  }
  return a;
}

}  // namespace calmride::app::protocol
