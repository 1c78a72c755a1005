#include "calmride/drives/trajectory.hpp"

#include "calmride/core/csv.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace calmride::drives {
namespace {

constexpr double kMaxStep = 100.0;   // m between consecutive points
constexpr double kMaxSpeed = 100.0;  // m/s

// A point's place in its file: a CSV's row and column, a solution's state element and quantity.
InputError row_error(const Trajectory& tr, std::size_t i, const char* column, double value,
                     const std::string& problem) {
  const std::string where = tr.element.empty() ? "row " + std::to_string(tr.lines[i]) + ", column " + column
                                               : tr.element + "[" + std::to_string(tr.lines[i]) + "] (" + column + ")";
  return InputError(tr.source, where, number_text(value), problem);
}

// v at each point from the path length between its neighbours over their time difference.
std::vector<double> derived_speeds(const Trajectory& tr) {
  const std::size_t n = tr.t.size();
  const auto gap = [&](std::size_t a, std::size_t b) { return std::hypot(tr.x[b] - tr.x[a], tr.y[b] - tr.y[a]); };
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    const double path = (k > 0 ? gap(a, k) : 0.0) + (k + 1 < n ? gap(k, b) : 0.0);
    v[k] = path / (tr.t[b] - tr.t[a]);
  }
  return v;
}

}  // namespace

void check_trajectory(const Trajectory& tr) {
  if (tr.t.size() < 2)
    throw InputError(tr.source, tr.element.empty() ? "rows" : tr.element, std::to_string(tr.t.size()),
                     "a trajectory needs at least 2 points");
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    if (i > 0 && !(tr.t[i] > tr.t[i - 1]))
      throw row_error(tr, i, "t", tr.t[i], "times must increase (previous " + number_text(tr.t[i - 1]) + " s)");
    if (i > 0 && !(std::hypot(tr.x[i] - tr.x[i - 1], tr.y[i] - tr.y[i - 1]) <= kMaxStep))
      throw row_error(tr, i, "x", tr.x[i], "is more than " + number_text(kMaxStep) + " m from the previous point");
    if (!tr.v.empty() && !(tr.v[i] >= 0.0 && tr.v[i] <= kMaxSpeed))
      throw row_error(tr, i, "v", tr.v[i], "expected a speed within [0, " + number_text(kMaxSpeed) + "] m/s");
  }
}

Trajectory read_trajectory_csv(const std::filesystem::path& path) {
  const core::NumericCsv csv = core::read_numeric_csv(path, {"t", "x", "y"});
  Trajectory tr;
  tr.source = path.string();
  const std::size_t ct = csv.index("t"), cx = csv.index("x"), cy = csv.index("y");
  const std::optional<std::size_t> cv = csv.find("v"), ch = csv.find("heading"), cax = csv.find("ax"),
                                   cay = csv.find("ay");
  if (cax.has_value() != cay.has_value())
    throw InputError(tr.source, "header", cax ? "ax" : "ay", "give ax and ay together (or neither)");
  tr.speeds_given = cv.has_value();
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::vector<double>& r = csv.rows[i];
    tr.lines.push_back(csv.lines[i]);
    tr.t.push_back(r[ct]), tr.x.push_back(r[cx]), tr.y.push_back(r[cy]);
    if (cv) tr.v.push_back(r[*cv]);
    if (ch) tr.heading.push_back(r[*ch]);
    if (cax) tr.ax.push_back(r[*cax]), tr.ay.push_back(r[*cay]);
  }
  check_trajectory(tr);
  if (!cv) {  // the same range as a v column's: times in ms or steps give speeds no car drives
    tr.v = derived_speeds(tr);
    for (std::size_t i = 0; i < tr.v.size(); ++i)
      if (!(tr.v[i] <= kMaxSpeed))
        throw row_error(tr, i, "t", tr.t[i],
                        "the speed its positions and times give, " + number_text(tr.v[i]) + " m/s, exceeds " +
                            number_text(kMaxSpeed) + " m/s (are the times in seconds?)");
  }
  return tr;
}

namespace {

struct Projected {
  std::vector<double> s, offset, v, t, ax, ay;
  std::vector<std::size_t> point;  // the trajectory point of each entry
};

// The foot of `point` on the route's centre from the guess `s` (the stations' polyline
// is off the curve by up to d^2 k / 8 between stations: mm that twice differentiated
// would be tenths of m/s^2): Newton's method on (point - c(s)) . tangent(s) = 0.
// Returns the station and the signed offset (m, + left).
std::pair<double, double> foot_on(const scenarios::Route& route, const Eigen::Vector2d& point, double s) {
  for (int it = 0; it < 4; ++it) {
    const scenarios::CentrePoint c = route.at(s);
    const Eigen::Vector2d r = point - c.position(), tangent(std::cos(c.heading), std::sin(c.heading));
    const double along = r.dot(tangent), across = r.dot(c.left_normal());
    const double next = std::clamp(s + along / std::max(0.1, 1.0 - c.curvature * across), 0.0, route.length());
    if (std::abs(next - s) < 1e-9) break;
    s = next;
  }
  const scenarios::CentrePoint c = route.at(s);
  return {s, (point - c.position()).dot(c.left_normal())};
}

// A point whose foot is a route end but which lies farther along the road than that end
// (before the start, beyond the end): the route does not hold it.
constexpr double kBeyondEnd = 1.0;  // m
void check_within_ends(const Trajectory& tr, std::size_t i, const scenarios::Route& route, double s) {
  if (s > 0.0 && s < route.length()) return;
  const scenarios::CentrePoint c = route.at(s);
  const double along = (Eigen::Vector2d(tr.x[i], tr.y[i]) - c.position()).dot(c.tangent());
  if (s <= 0.0 && along < -kBeyondEnd)
    throw row_error(tr, i, "x", tr.x[i],
                    "(y " + number_text(tr.y[i]) + ") lies " + number_text(-along) + " m before the start of " +
                        route.scenario().name + "'s route");
  if (s >= route.length() && along > kBeyondEnd)
    throw row_error(tr, i, "x", tr.x[i],
                    "(y " + number_text(tr.y[i]) + ") lies " + number_text(along) + " m beyond the end of " +
                        route.scenario().name + "'s route (" + number_text(route.length()) + " m)");
}

// Each point's station and offset on the lane centre, searched from the previous
// point's match as far ahead as the points are apart. Standing points (no progress)
// keep their first entry.
Projected project(const Trajectory& tr, const scenarios::Route& route) {
  const scenarios::Polyline lane = scenarios::centre_line(route);
  Projected p;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::Vector2d point(tr.x[i], tr.y[i]);
    const std::size_t j = std::min(i + 1, tr.t.size() - 1), h = j == i ? i - 1 : i;
    const double heading = tr.heading.empty() ? std::atan2(tr.y[j] - tr.y[h], tr.x[j] - tr.x[h]) : tr.heading[i];
    const scenarios::PathErrors e =
        p.s.empty() ? lane.errors(point, heading)
                    : lane.errors_ahead(point, heading, p.s.back(),
                                        std::hypot(tr.x[i] - tr.x[p.point.back()], tr.y[i] - tr.y[p.point.back()]));
    const auto [s, lateral] = foot_on(route, point, std::min(e.along, route.length()));
    check_within_ends(tr, i, route, s);
    if (!(std::abs(lateral) <= route.lane_width_at(s) + scenarios::kOffRoadMargin))
      throw row_error(tr, i, "x", tr.x[i],
                      "(y " + number_text(tr.y[i]) + ") is " + number_text(std::abs(lateral)) +
                          " m from the lane centre of " + route.scenario().name + ", off the road");
    if (!p.s.empty() && s < p.s.back() - 0.5)
      throw row_error(tr, i, "x", tr.x[i],
                      "goes back along the route (s " + number_text(s) + " m after " + number_text(p.s.back()) + " m)");
    if (!p.s.empty() && s <= p.s.back() + 1e-6) continue;
    p.s.push_back(s), p.offset.push_back(lateral), p.v.push_back(tr.v[i]), p.t.push_back(tr.t[i]);
    if (!tr.ax.empty()) p.ax.push_back(tr.ax[i]), p.ay.push_back(tr.ay[i]);
    p.point.push_back(i);
  }
  return p;
}

// The route's stations within [first, last], with the ends themselves where no
// station lies within a quarter of the spacing.
std::vector<double> stations_within(const scenarios::Route& route, double first, double last) {
  const double spacing = route.scenario().station_spacing;
  std::vector<double> s{first};
  for (const scenarios::Station& st : route.stations())
    if (st.s > first + 0.25 * spacing && st.s < last - 0.25 * spacing) s.push_back(st.s);
  if (last > first) s.push_back(last);
  return s;
}

double interpolate(const std::vector<double>& keys, const std::vector<double>& values, double x) {
  const core::Bracket b = core::bracket(keys, x);
  return core::lerp(values[b.lower], values[b.upper], b.fraction);
}

// The file's accelerations at the stations against the plan's (from its path and speeds).
void compare_accelerations(const Projected& p, const std::vector<double>& s, TrajectoryPlan& out) {
  double sum = 0.0, worst = -1.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const planner::PlanRow& row = out.plan.rows[k];
    const double miss = std::hypot(interpolate(p.s, p.ax, s[k]) - row.ax, interpolate(p.s, p.ay, s[k]) - row.ay);
    sum += miss * miss;
    if (miss > worst) worst = miss, out.check.acceleration_max_at = row.t;
  }
  out.check.acceleration_rms_disagreement = std::sqrt(sum / static_cast<double>(s.size()));
  out.check.acceleration_max_disagreement = worst;
}

}  // namespace

TrajectoryPlan trajectory_plan(const Trajectory& tr, const scenarios::Route& route,
                               const planner::ComfortSettings& comfort) {
  const Projected p = project(tr, route);
  const std::vector<double> s = stations_within(route, p.s.front(), p.s.back());
  if (s.size() < 2 || p.s.back() - p.s.front() < route.scenario().station_spacing)
    throw InputError(tr.source, "", number_text(p.s.back() - p.s.front()) + " m",
                     "the trajectory covers less than one station spacing of " + route.scenario().name);
  std::vector<double> offsets, speeds;
  for (const double x : s) offsets.push_back(interpolate(p.s, p.offset, x)), speeds.push_back(interpolate(p.s, p.v, x));
  for (std::size_t k = 1; k < s.size(); ++k)
    if (speeds[k] + speeds[k - 1] < 0.1)
      throw row_error(tr, p.point[core::bracket(p.s, s[k]).lower], "v", speeds[k],
                      "the trajectory stands still near s = " + number_text(s[k]) + " m (calmride plans keep moving)");
  const scenarios::CentrePoint c0 = route.at(s.front());
  const Eigen::Vector2d first = c0.position() + offsets.front() * c0.left_normal();
  const Eigen::Vector2d towards =
      Eigen::Vector2d(tr.x[p.point[1]], tr.y[p.point[1]]) - Eigen::Vector2d(tr.x[0], tr.y[0]);
  const Eigen::Vector2d previous = first - std::max(s[1] - s[0], 0.5) * towards.normalized();

  TrajectoryPlan out;
  out.plan = planner::assemble_plan(route, planner::Objective::ma, 1.0, comfort, s, offsets, speeds, previous);
  out.plan.mode = planner::PlanOrigin::external;
  TrajectoryCheck& c = out.check;
  c.s_first = s.front(), c.s_last = s.back();
  for (std::size_t k = 0; k < s.size(); ++k) {
    c.max_offset = std::max(c.max_offset, std::abs(offsets[k]));
    if (offsets[k] > route.y_max_at(s[k]) + 1e-9 || offsets[k] < route.y_min_at(s[k]) - 1e-9) ++c.outside_bounds;
    const double over = speeds[k] - route.v_max_at(s[k]);
    if (over > 1e-9) ++c.above_speed_limit, c.max_over_speed = std::max(c.max_over_speed, over);
    const double file_t = interpolate(p.s, p.t, s[k]) - p.t.front();
    c.max_time_disagreement = std::max(c.max_time_disagreement, std::abs(out.plan.rows[k].t - file_t));
  }
  if (!p.ax.empty()) compare_accelerations(p, s, out);
  return out;
}

std::string brief_report(const TrajectoryCheck& c, const Trajectory& tr) {
  std::ostringstream out;
  out << "trajectory    " << core::printable(tr.source) << ": " << tr.t.size() << " points over "
      << core::fixed(tr.t.back() - tr.t.front(), 2) << " s, speeds " << (tr.speeds_given ? "given" : "from positions")
      << "\n"
      << "on the route  s " << core::fixed(c.s_first, 1) << "-" << core::fixed(c.s_last, 1) << " m, largest offset "
      << core::fixed(c.max_offset, 2) << " m; " << c.outside_bounds << " stations beyond the lateral bounds, "
      << c.above_speed_limit << " above the speed limit"
      << (c.above_speed_limit ? " (by up to " + core::fixed(c.max_over_speed * 3.6, 1) + " km/h)" : "") << "\n"
      << "times         the file's against the path's and speeds': " << core::fixed(c.max_time_disagreement, 3)
      << " s apart at most\n";
  if (c.acceleration_rms_disagreement)
    out << "accelerations the file's ax, ay against its path's and speeds': RMS "
        << core::fixed(*c.acceleration_rms_disagreement, 2) << " m/s^2, at most "
        << core::fixed(*c.acceleration_max_disagreement, 2) << " m/s^2 (t = " << core::fixed(c.acceleration_max_at, 2)
        << " s); the comfort figures are the path's\n";
  return out.str();
}

nlohmann::json to_json(const TrajectoryCheck& c, const Trajectory& tr) {
  nlohmann::json j = {{"source", tr.source},
                      {"points", tr.t.size()},
                      {"duration_s", tr.t.back() - tr.t.front()},
                      {"speeds_given", tr.speeds_given},
                      {"s_first_m", c.s_first},
                      {"s_last_m", c.s_last},
                      {"max_offset_m", c.max_offset},
                      {"stations_outside_bounds", c.outside_bounds},
                      {"stations_above_speed_limit", c.above_speed_limit},
                      {"max_over_speed_mps", c.max_over_speed},
                      {"max_time_disagreement_s", c.max_time_disagreement}};
  if (c.acceleration_rms_disagreement)
    j["accelerations"] = {{"rms_disagreement_mps2", *c.acceleration_rms_disagreement},
                          {"max_disagreement_mps2", *c.acceleration_max_disagreement},
                          {"max_at_s", c.acceleration_max_at}};
  return j;
}

}  // namespace calmride::drives
