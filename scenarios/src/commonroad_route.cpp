// A route along a chain of CommonRoad lanelets: the chain (named, or from a
// planning problem's initial state towards its goal through successors), the
// centre line (the smoothest within a few cm of the lanelets' centre points),
// widths, speed limits, the start state, and what is drawn.
#include "calmride/scenarios/commonroad.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "clothoid.hpp"
#include "centre_smoothing.hpp"
#include "points_lane.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <queue>
#include <sstream>
#include <unordered_set>

namespace calmride::scenarios::commonroad {
namespace {

constexpr double kSpacing = 1.0;           // m between the points smoothed
constexpr double kThinning = 0.003;        // m: smoothed points dropped lie this close to the chords kept
constexpr double kPieceTolerance = 0.006;  // m: a clothoid piece may stray this far from the smoothed points
constexpr int kMaxRefinements = 20;        // passes keeping more points where a piece strays
constexpr double kMaxLinkGap = 0.5;        // m between a lanelet's end and its successor's start
constexpr double kUrbanDefault = 50.0 / 3.6, kHighwayDefault = 130.0 / 3.6;  // m/s where no limit is given
constexpr std::size_t kMaxChain = 10000;                                     // lanelets followed without a goal
// A start off the lane's centre: the lateral bounds close from it over this long at its speed, this far at least.
constexpr double kStartOpeningTime = 3.0, kMinStartOpening = 20.0;  // s, m

std::string lanelet_element(const std::string& id) { return "lanelet[id=" + id + "]"; }

bool is_highway(const Lanelet& l) {
  for (const std::string& t : l.types)
    if (t == "highway" || t == "interstate" || t == "freeway" || t == "country") return true;
  return false;
}

// Where a file gives no limit: 50 km/h, or the planning problem's initial speed when higher.
double default_limit(const PlanningProblem* problem) {
  return std::max(kUrbanDefault, problem ? problem->velocity : 0.0);
}

// A lanelet's speed limit: its own, else 130 km/h on highway-like lanelets, else `default_v_max`.
double limit_of(const Lanelet& l, double default_v_max) {
  return l.v_max.value_or(is_highway(l) ? kHighwayDefault : default_v_max);
}

// Whether p lies inside the lanelet's outline.
bool contains(const Lanelet& l, const Eigen::Vector2d& p) {
  return scenarios::contains(lane_outline(l.left, l.right), p);
}

// The closest point of a polyline to p: segment index and fraction along it.
std::pair<std::size_t, double> closest_on(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p) {
  std::pair<std::size_t, double> best{0, 0.0};
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d d = line[i + 1] - line[i];
    const double u = d.squaredNorm() > 0.0 ? std::clamp((p - line[i]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    const double dist = (line[i] + u * d - p).norm();
    if (dist < best_d) best_d = dist, best = {i, u};
  }
  return best;
}

// The centre line's direction (rad) nearest p.
double direction_near(const Lanelet& l, const Eigen::Vector2d& p) { return lane_direction_near(l.left, l.right, p); }

// The distance (m) of p from the nearest lanelet's outline (0 inside one).
double nearest_lanelet(const Document& d, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Lanelet& l : d.lanelets) {
    best = std::min(best, distance(lane_outline(l.left, l.right), p));
  }
  return best;
}

std::string off_lanelets_text(double distance) {
  return distance == 0.0 ? "the lanelets under it run the other way"
                         : "the nearest lanelet is " + number_text(distance) + " m away";
}

// The lanelet under a planning problem's initial state: of those containing it,
// the one whose direction there is nearest the state's orientation.
const Lanelet* lanelet_under(const Document& d, const PlanningProblem& p) {
  const Lanelet* best = nullptr;
  double best_turn = core::kPi / 2.0;  // driving against a lanelet is not driving along it
  for (const Lanelet& l : d.lanelets)
    if (contains(l, p.position)) {
      const double turn = std::abs(std::remainder(direction_near(l, p.position) - p.orientation, core::kTwoPi));
      if (turn < best_turn) best_turn = turn, best = &l;
    }
  return best;
}

// The goal's lanelets: those it names and those under its shapes' centres.
std::unordered_set<std::string> goal_lanelets(const Document& d, const PlanningProblem& p) {
  std::unordered_set<std::string> out(p.goal_lanelets.begin(), p.goal_lanelets.end());
  for (const Eigen::Vector2d& g : p.goal_points)
    for (const Lanelet& l : d.lanelets)
      if (contains(l, g)) out.insert(l.id);
  return out;
}

// The shortest chain (by centre-line length) from `start` through successors to a goal
// lanelet; none reachable (or no goal): successors followed, the first of each, to the end.
std::vector<const Lanelet*> chain_to_goal(const Document& d, const Lanelet& start,
                                          const std::unordered_set<std::string>& goals, std::string& how) {
  std::map<std::string, std::pair<double, std::string>> best{{start.id, {0.0, ""}}};  // id -> (length, previous)
  using Item = std::pair<double, std::string>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  open.push({0.0, start.id});
  while (!open.empty() && !goals.empty()) {
    const auto [length, id] = open.top();
    open.pop();
    if (length > best[id].first) continue;
    if (goals.count(id)) {
      std::vector<const Lanelet*> chain;
      for (std::string at = id; !at.empty(); at = best[at].second) chain.push_back(d.find(at));
      std::reverse(chain.begin(), chain.end());
      how = "through successors to the goal's lanelet " + id;
      return chain;
    }
    const Lanelet& l = *d.find(id);
    const double to = length + l.length();
    for (const std::string& next : l.successors) {
      const auto it = best.find(next);
      if (it == best.end() || to < it->second.first) best[next] = {to, id}, open.push({to, next});
    }
  }
  how = goals.empty() ? "the goal names no lanelet: along the first successors to the end"
                      : "no goal lanelet is reached through successors (no lane changes): along the first "
                        "successors to the end";
  std::vector<const Lanelet*> chain{&start};
  std::unordered_set<std::string> seen{start.id};
  while (!chain.back()->successors.empty() && chain.size() < kMaxChain &&
         seen.insert(chain.back()->successors.front()).second)
    chain.push_back(d.find(chain.back()->successors.front()));
  return chain;
}

// The named chain, each a successor of the one before.
std::vector<const Lanelet*> named_chain(const Document& d, const std::vector<std::string>& ids) {
  std::vector<const Lanelet*> chain;
  for (const std::string& id : ids) {
    const Lanelet* l = d.find(id);
    if (!l) throw InputError(d.source, "--lanelet", id, "names no lanelet of the file");
    if (!chain.empty()) {
      const std::vector<std::string>& next = chain.back()->successors;
      if (std::find(next.begin(), next.end(), id) == next.end()) {
        std::string list;
        for (const std::string& n : next) list += (list.empty() ? "" : ", ") + n;
        throw InputError(d.source, "--lanelet", id,
                         "is not a successor of lanelet " + chain.back()->id +
                             " (its successors: " + (list.empty() ? "none" : list) + ")");
      }
    }
    chain.push_back(l);
  }
  return chain;
}

const PlanningProblem& problem_named(const Document& d, const std::optional<std::string>& id) {
  if (d.problems.empty())
    throw InputError(d.source, "planningProblem", "",
                     "the file has no planning problem; name the route with --lanelet");
  if (!id) return d.problems.front();
  for (const PlanningProblem& p : d.problems)
    if (p.id == *id) return p;
  throw InputError(d.source, "--planning-problem", *id, "names no planning problem of the file");
}

// Centre points of the chain, joined where one lanelet ends and the next starts.
std::vector<internal::CentreVertex> centre_of(const Document& d, const std::vector<const Lanelet*>& chain,
                                              double default_v_max) {
  std::vector<internal::CentreVertex> out;
  const Lanelet* previous = nullptr;
  for (const Lanelet* l : chain) {
    const std::vector<Eigen::Vector2d> c = l->centre();
    if (previous && (c.front() - out.back().at).norm() > kMaxLinkGap)
      throw InputError(d.source, lanelet_element(l->id),
                       "gap " + number_text((c.front() - out.back().at).norm()) + " m",
                       "does not start where lanelet " + previous->id + " ends, though it is its successor");
    const double v_max = limit_of(*l, default_v_max);
    if (previous) out.back().v_max = v_max;  // the joint starts this lanelet: its limit from there on
    for (std::size_t i = previous ? 1 : 0; i < c.size(); ++i)
      out.push_back({c[i], (l->left[i] - l->right[i]).norm(), v_max, "lanelet " + l->id, std::nullopt});
    previous = l;
  }
  return out;
}

// Which points Douglas-Peucker keeps: those farther than `tolerance` from the chord
// between the points kept around them.
std::vector<bool> douglas_peucker(const std::vector<internal::CentreVertex>& pts, double tolerance) {
  std::vector<bool> keep(pts.size(), false);
  keep.front() = keep.back() = true;
  std::vector<std::pair<std::size_t, std::size_t>> spans{{0, pts.size() - 1}};
  while (!spans.empty()) {
    const auto [a, b] = spans.back();
    spans.pop_back();
    double worst = tolerance;
    std::size_t at = a;
    const Eigen::Vector2d d = pts[b].at - pts[a].at;
    for (std::size_t i = a + 1; i < b; ++i) {
      const Eigen::Vector2d r = pts[i].at - pts[a].at;
      const double u = d.squaredNorm() > 0.0 ? std::clamp(r.dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      if (const double off = (r - u * d).norm(); off > worst) worst = off, at = i;
    }
    if (at != a) keep[at] = true, spans.push_back({a, at}), spans.push_back({at, b});
  }
  return keep;
}

// The kept points; a kept segment is as narrow, and its limit as low, as the
// narrowest and lowest it replaces.
std::vector<internal::CentreVertex> kept_points(const std::vector<internal::CentreVertex>& pts,
                                                const std::vector<bool>& keep) {
  std::vector<internal::CentreVertex> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!out.empty()) {
      internal::CentreVertex& last = out.back();
      last.lane_width = std::min(last.lane_width, pts[i].lane_width);
      if (!keep[i] && pts[i].v_max) last.v_max = std::min(last.v_max.value_or(*pts[i].v_max), *pts[i].v_max);
    }
    if (keep[i]) out.push_back(pts[i]);
  }
  return out;
}

// How far a piece strays from the points pts[a..b] it stands for (m), on 0.25 m steps.
double strays(const Primitive& piece, const std::vector<internal::CentreVertex>& pts, std::size_t a, std::size_t b) {
  std::vector<Eigen::Vector2d> line;
  for (std::size_t i = a; i <= b; ++i) line.push_back(pts[i].at);
  // The piece runs along the points within mm: each sample's nearest segment is found by
  // walking on from the previous sample's (linear in the points, not quadratic).
  const auto gap = [&](std::size_t i, const Eigen::Vector2d& q) {
    const Eigen::Vector2d d = line[i + 1] - line[i];
    const double u = d.squaredNorm() > 0.0 ? std::clamp((q - line[i]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return (line[i] + u * d - q).norm();
  };
  double worst = 0.0;
  std::size_t segment = 0;
  const int n = std::max(2, static_cast<int>(std::ceil(piece.length / 0.25)));
  for (int k = 1; k < n; ++k) {
    const Pose2 p = internal::advance(*piece.start, piece.curvature,
                                      (piece.curvature_end - piece.curvature) / piece.length, piece.length * k / n);
    const Eigen::Vector2d q(p.x, p.y);
    while (segment + 2 < line.size() && gap(segment + 1, q) <= gap(segment, q)) ++segment;
    worst = std::max(worst, gap(segment, q));
  }
  return worst;
}

// Clothoid pieces along the centre points: the smoothest line within `band` of their
// polyline (centre_smoothing.hpp), thinned by Douglas-Peucker within kThinning; and how
// the smoothing stopped.
struct Fitted {
  std::vector<Primitive> pieces;
  core::MethodStatus smoothing = core::MethodStatus::converged;
  int rounds = 0;
};
Fitted fitted_pieces(const std::vector<internal::CentreVertex>& all, double band, const std::string& source) {
  std::vector<internal::CentreVertex> pts;
  for (const auto& p : all)
    if (pts.empty() || (p.at - pts.back().at).norm() > 1e-3) pts.push_back(p);
  if (pts.size() < 2) throw InputError(source, all.front().label, "", "leaves no route to drive");
  const internal::Smoothed smoothed = internal::smoothest_within(pts, {kSpacing, band});
  const std::vector<internal::CentreVertex>& smooth = smoothed.points;
  std::vector<bool> keep = douglas_peucker(smooth, kThinning);
  for (std::size_t i = 1; i < smooth.size(); ++i)  // a speed limit starts where its lanelet does
    if (smooth[i].v_max != smooth[i - 1].v_max) keep[i] = true;
  // A piece's curvature is linear: where the smooth line's is not, the piece strays;
  // then the middle point it stands for is kept too.
  for (int pass = 0;; ++pass) {
    std::vector<Primitive> pieces = internal::primitives_through(kept_points(smooth, keep), source);
    std::vector<std::size_t> at;
    for (std::size_t i = 0; i < smooth.size(); ++i)
      if (keep[i]) at.push_back(i);
    bool refined = false;
    for (std::size_t j = 0; j + 1 < at.size() && pass < kMaxRefinements; ++j)
      if (at[j + 1] > at[j] + 1 && strays(pieces[j], smooth, at[j], at[j + 1]) > kPieceTolerance)
        keep[(at[j] + at[j + 1]) / 2] = true, refined = true;
    if (!refined) return {std::move(pieces), smoothed.status, smoothed.rounds};
  }
}

// Cuts the centre points at the closest point to `p`: the route starts there.
// Returns the signed offset of p from the line (m, + left).
double start_at(std::vector<internal::CentreVertex>& pts, const Eigen::Vector2d& p) {
  std::vector<Eigen::Vector2d> line;
  for (const auto& v : pts) line.push_back(v.at);
  const auto [i, u] = closest_on(line, p);
  const Eigen::Vector2d d = (line[i + 1] - line[i]).normalized(), on = line[i] + u * (line[i + 1] - line[i]);
  internal::CentreVertex first = pts[i];
  first.at = on;
  first.lane_width = pts[i].lane_width + u * (pts[i + 1].lane_width - pts[i].lane_width);
  pts.erase(pts.begin(), pts.begin() + static_cast<std::ptrdiff_t>(i) + 1);
  if ((pts.front().at - on).norm() > 0.05)
    pts.insert(pts.begin(), first);
  else
    pts.front().lane_width = first.lane_width;
  const Eigen::Vector2d r = p - on;
  return d.x() * r.y() - d.y() * r.x();
}

void draw_lanelets(const Document& d, const std::vector<const Lanelet*>& chain, Scenario& s) {
  for (const Lanelet& l : d.lanelets) {
    LaneStrip strip;
    strip.type = "driving";
    for (std::size_t i = 0; i < l.left.size(); ++i)
      strip.left.emplace_back(l.left[i].x(), l.left[i].y(), 0.0),
          strip.right.emplace_back(l.right[i].x(), l.right[i].y(), 0.0);
    strip.on_route = std::find(chain.begin(), chain.end(), &l) != chain.end();
    s.lanes_drawn.push_back(std::move(strip));
  }
}

// Obstacles as boxes, their times counted from the planning problem's initial step.
void draw_obstacles(const Document& d, int first_step, Scenario& s) {
  for (const Obstacle& o : d.obstacles) {
    MovingBox box;
    box.label = std::string(o.dynamic ? "dynamic" : "static") + " obstacle " + o.id +
                (o.type.empty() ? "" : " (" + o.type + ")");
    box.length = o.length, box.width = o.width;
    for (const Obstacle::State& st : o.states)
      box.states.push_back({(st.time_step - first_step) * d.time_step, st.x, st.y, st.orientation});
    s.boxes_drawn.push_back(std::move(box));
  }
}

std::string chain_text(const std::vector<const Lanelet*>& chain) {
  std::string ids;
  for (const Lanelet* l : chain) ids += (ids.empty() ? "" : ", ") + l->id;
  return ids;
}

}  // namespace

Scenario import_route(const Document& d, const RoadSelection& selection) {
  if (!selection.opendrive_empty())
    throw InputError(d.source, "--road/--lane", to_string(ScenarioRef{"", selection}),
                     "apply to OpenDRIVE roads; a CommonRoad route is named by --lanelet or --planning-problem");
  Scenario s;
  s.source = d.source;
  s.name = d.benchmark_id.empty() ? std::filesystem::path(d.source).stem().string() : d.benchmark_id;
  std::vector<const Lanelet*> chain;
  const PlanningProblem* problem = nullptr;
  std::string how = "as named (--lanelet)";
  if (!selection.lanelets.empty()) chain = named_chain(d, selection.lanelets);
  if (selection.planning_problem || selection.lanelets.empty()) {
    problem = &problem_named(d, selection.planning_problem);
    const Lanelet* under = lanelet_under(d, *problem);
    const std::string element = "planningProblem[id=" + problem->id + "]/initialState/position";
    if (!under)
      throw InputError(d.source, element,
                       "(" + number_text(problem->position.x()) + ", " + number_text(problem->position.y()) + ")",
                       "lies on no lanelet driven in its orientation (" + number_text(problem->orientation) + " rad; " +
                           off_lanelets_text(nearest_lanelet(d, problem->position)) + ")");
    if (chain.empty())
      chain = chain_to_goal(d, *under, goal_lanelets(d, *problem), how);
    else if (chain.front() != under)
      throw InputError(d.source, element, "lanelet " + under->id,
                       "is not the first --lanelet (" + chain.front()->id + ")");
  }
  const double default_v_max = default_limit(problem);
  std::vector<internal::CentreVertex> pts = centre_of(d, chain, default_v_max);
  if (problem) {
    s.initial_offset = start_at(pts, problem->position);
    s.start_opening = std::max(kMinStartOpening, kStartOpeningTime * problem->velocity);
  }
  Fitted fitted = fitted_pieces(pts, selection.centre_band.value_or(kCentreBand), d.source);
  s.primitives = std::move(fitted.pieces);
  s.start = *s.primitives.front().start;
  s.lane_width = s.primitives.front().lane_width;
  s.v_max = default_v_max;
  const double limit_at_start = s.primitives.front().v_max.value_or(s.v_max);
  s.initial_speed = problem ? std::clamp(problem->velocity, s.v_min, limit_at_start) : limit_at_start;
  s.description = "CommonRoad " + d.version + " " + s.name + ": lanelets " + chain_text(chain) +
                  (problem ? ", planning problem " + problem->id + " " + how : "");
  if (problem && problem->velocity != s.initial_speed)  // the planner starts within its speed bounds
    s.description += "; its initial speed " + number_text(problem->velocity) + " m/s planned from " +
                     number_text(s.initial_speed) + " m/s, the bound at the start";
  if (fitted.smoothing != core::MethodStatus::converged)  // the line is usable, not the smoothest
    s.description += "; centre smoothing: " + std::string(core::to_string(fitted.smoothing)) + " after " +
                     std::to_string(fitted.rounds) + " active-set rounds";
  s.time_step = d.time_step;
  draw_lanelets(d, chain, s);
  draw_obstacles(d, problem ? problem->time_step : 0, s);
  return s;
}

std::string describe(const Document& d) {
  using core::printable;
  std::ostringstream out;
  out << "file          " << printable(d.source) << " (CommonRoad " << d.version << ")\n";
  if (!d.benchmark_id.empty()) out << "benchmark     " << printable(d.benchmark_id) << "\n";
  out << "lanelets      " << d.lanelets.size() << ", planning problems " << d.problems.size() << ", obstacles "
      << d.obstacles.size() << " (time step " << number_text(d.time_step) << " s)\n\n";
  auto pad = [](std::string text, std::size_t width) {
    if (text.size() < width) text.append(width - text.size(), ' ');
    return text + " ";
  };
  out << "lanelet     length m  successors            type          speed limit\n";
  for (const Lanelet& l : d.lanelets) {
    std::string next, types;
    for (const std::string& n : l.successors) next += (next.empty() ? "" : ",") + printable(n);
    for (const std::string& t : l.types) types += (types.empty() ? "" : ",") + printable(t);
    out << pad(printable(l.id), 11) << pad(core::fixed(l.length(), 1), 9) << pad(next.empty() ? "-" : next, 21)
        << pad(types.empty() ? "-" : types, 13)
        << (l.v_max ? core::fixed(*l.v_max * 3.6, 1) + " km/h" : std::string("-")) << "\n";
  }
  for (const PlanningProblem& p : d.problems) {
    out << "\nplanning problem " << printable(p.id) << ": start (" << core::fixed(p.position.x(), 2) << ", "
        << core::fixed(p.position.y(), 2) << ") m, orientation " << core::fixed(p.orientation, 3) << " rad, "
        << core::fixed(p.velocity, 2) << " m/s at step " << p.time_step << "\n  goal";
    std::string lanelets;
    for (const std::string& g : p.goal_lanelets) lanelets += (lanelets.empty() ? "" : ",") + printable(g);
    if (!lanelets.empty()) out << " lanelets " << lanelets;
    for (const Eigen::Vector2d& g : p.goal_points)
      out << " area at (" << core::fixed(g.x(), 2) << ", " << core::fixed(g.y(), 2) << ")";
    if (p.goal_time) out << ", steps " << number_text(p.goal_time->low) << "-" << number_text(p.goal_time->high);
    if (p.goal_velocity)
      out << ", " << number_text(p.goal_velocity->low) << "-" << number_text(p.goal_velocity->high) << " m/s";
    out << "\n";
  }
  return out.str();
}

}  // namespace calmride::scenarios::commonroad

namespace calmride::scenarios::commonroad {

World world_of(const Document& d, const std::optional<std::string>& problem_id) {
  World w;
  w.source = d.source;
  w.benchmark_id = d.benchmark_id;
  w.time_step = d.time_step;
  const PlanningProblem* problem = d.problems.empty() && !problem_id ? nullptr : &problem_named(d, problem_id);
  const double default_v_max = default_limit(problem);
  for (const Lanelet& l : d.lanelets) {
    w.lanes.push_back(road_lane(l.id, l.left, l.right, limit_of(l, default_v_max)));
    w.lanes.back().successors = l.successors, w.lanes.back().predecessors = l.predecessors;
  }
  for (const Obstacle& o : d.obstacles) {
    RoadUser u{o.id, o.type, o.dynamic, o.shapes, {}};
    for (const Obstacle::State& st : o.states)
      u.states.push_back({st.time_step * d.time_step, st.x, st.y, st.orientation});
    w.users.push_back(std::move(u));
  }
  if (!problem) return w;
  w.problem = problem->id;
  w.start = StartState{"planningProblem[id=" + problem->id + "]/initialState", problem->position, problem->orientation,
                       problem->velocity, problem->time_step};
  w.goal = problem->goals;
  return w;
}

}  // namespace calmride::scenarios::commonroad
