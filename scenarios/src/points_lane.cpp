// A lane from points: a clothoid from each point to the next, starting at the point
// with the tangent of the circle through it and its neighbours and ending at the next
// point with its (so a route built from them meets every point).
#include "calmride/core/constants.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/scenario.hpp"
#include "clothoid.hpp"
#include "points_lane.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <filesystem>

namespace calmride::scenarios {
namespace {

constexpr double kMinSpacing = 0.5;  // m between kept points
constexpr double kMaxMiss = 1e-6;    // m (and rad) by which a piece may miss the next point

// a - b wrapped to (-pi, pi].
double turn_between(double a, double b) { return std::remainder(a - b, core::kTwoPi); }

// The clothoid from `from` that ends at `to` (position and heading): its start and end
// curvature and its length, by damped Newton's method on the end pose from the small-turn
// guess (end heading from the mean curvature, chord direction from the weighted one).
// The fourth entry is how far its end misses `to` (m and rad, as one norm).
Eigen::Vector4d clothoid_between(const Pose2& from, const Pose2& to) {
  const double c = std::hypot(to.x - from.x, to.y - from.y);
  const double turn = turn_between(to.heading, from.heading);
  const double bend = turn_between(std::atan2(to.y - from.y, to.x - from.x), from.heading);
  Eigen::Vector3d k(6.0 * bend / c - 2.0 * turn / c, 4.0 * turn / c - 6.0 * bend / c, c);  // k0, k1, length
  const auto miss = [&](const Eigen::Vector3d& q) {
    const Pose2 end = internal::advance(from, q[0], (q[1] - q[0]) / q[2], q[2]);
    return Eigen::Vector3d(end.x - to.x, end.y - to.y, turn_between(end.heading, to.heading));
  };
  Eigen::Vector3d f = miss(k);
  for (int it = 0; it < 40 && f.norm() >= 1e-12 * std::max(1.0, c); ++it) {
    Eigen::Matrix3d jacobian;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[j] = 1e-7 * std::max(1.0, std::abs(k[j]));
      jacobian.col(j) = (miss(k + step) - miss(k - step)) / (2.0 * step[j]);
    }
    const Eigen::Vector3d step = jacobian.fullPivLu().solve(f);
    double scale = 1.0;  // halved while the step would not reduce the miss (or leave a positive length)
    for (int h = 0; h < 12; ++h, scale *= 0.5) {
      const Eigen::Vector3d trial = k - scale * step;
      if (trial[2] > 0.0 && miss(trial).norm() < f.norm()) break;
    }
    k -= scale * step;
    f = miss(k);
  }
  return {k[0], k[1], k[2], f.norm()};
}

}  // namespace

LanePoints read_lane_points(const std::string& path) {
  const core::NumericCsv csv = core::read_numeric_csv(path, {"x", "y"});
  LanePoints p;
  const std::size_t cx = csv.index("x"), cy = csv.index("y");
  const std::optional<std::size_t> cv = csv.find("v_max");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    p.x.push_back(csv.rows[i][cx]), p.y.push_back(csv.rows[i][cy]), p.rows.push_back(csv.lines[i]);
    if (!(std::abs(p.x.back()) <= core::kMaxCoordinate && std::abs(p.y.back()) <= core::kMaxCoordinate))
      throw InputError(path, "row " + std::to_string(csv.lines[i]) + ", column x", number_text(p.x.back()),
                       "coordinates must lie within 1e7 m of the origin");
    if (cv) p.v_max = std::max(p.v_max.value_or(0.0), csv.rows[i][*cv]), p.v_max_at.push_back(csv.rows[i][*cv]);
  }
  return p;
}

namespace internal {

std::vector<Primitive> primitives_through(const std::vector<CentreVertex>& pts, const std::string& source) {
  std::vector<double> chord(pts.size() - 1), heading(pts.size());
  for (std::size_t i = 0; i + 1 < pts.size(); ++i)
    chord[i] = std::atan2(pts[i + 1].at.y() - pts[i].at.y(), pts[i + 1].at.x() - pts[i].at.x());
  heading.front() = chord.front(), heading.back() = chord.back();
  // The tangent at a point of the circle through it and its neighbours: the chords'
  // turn shared in proportion to their lengths (exact for points on an arc, however spaced).
  for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
    const double before = (pts[i].at - pts[i - 1].at).norm(), after = (pts[i + 1].at - pts[i].at).norm();
    heading[i] = chord[i - 1] + before / (before + after) * turn_between(chord[i], chord[i - 1]);
  }
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (pts[i].heading) heading[i] = *pts[i].heading;
  std::vector<Primitive> out;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Pose2 from{pts[i].at.x(), pts[i].at.y(), heading[i]};
    const Pose2 to{pts[i + 1].at.x(), pts[i + 1].at.y(), heading[i + 1]};
    const Eigen::Vector4d k = clothoid_between(from, to);
    Primitive p;
    p.curvature = k[0], p.curvature_end = k[1], p.length = k[2];
    if (!(p.length > 0.0 && std::isfinite(p.curvature) && std::isfinite(p.curvature_end) && k[3] <= kMaxMiss))
      throw InputError(source, pts[i].label, "", "no clothoid joins this point to the next");
    p.kind = p.curvature != p.curvature_end ? Primitive::Kind::spiral
             : p.curvature != 0.0           ? Primitive::Kind::arc
                                            : Primitive::Kind::line;
    p.start = from;
    p.lane_width = std::min(pts[i].lane_width, pts[i + 1].lane_width);
    p.v_max = pts[i].v_max;
    p.segment_index = static_cast<int>(i);
    p.label = pts[i].label;
    for (const double curvature : {p.curvature, p.curvature_end})
      if (!radius_fits_lane(curvature, p.lane_width))
        throw InputError(source, p.label, "radius " + number_text(1.0 / std::abs(curvature)) + " m",
                         "the lane turns tighter than half its width (" + number_text(0.5 * p.lane_width) + " m)");
    out.push_back(p);
  }
  return out;
}

}  // namespace internal

Scenario points_scenario(const LanePoints& in, const std::string& source) {
  std::vector<internal::CentreVertex> pts;
  for (std::size_t i = 0; i < in.x.size(); ++i) {
    const Eigen::Vector2d at(in.x[i], in.y[i]);
    if (pts.empty() || (at - pts.back().at).norm() >= kMinSpacing)
      pts.push_back({at, kPointsLaneWidth,
                     i < in.v_max_at.size() ? std::optional<double>(in.v_max_at[i]) : std::nullopt,
                     "row " + std::to_string(i < in.rows.size() ? in.rows[i] : 0), std::nullopt});
  }
  if (pts.size() < 2)
    throw InputError(source, "rows", std::to_string(in.x.size()),
                     "a lane needs two points at least " + number_text(kMinSpacing) + " m apart");
  Scenario s;
  s.source = source;
  s.name = std::filesystem::path(source).stem().string();
  s.description = "lane through the " + std::to_string(pts.size()) + " points of " + source;
  s.lane_width = kPointsLaneWidth;
  if (in.v_max) s.v_max = *in.v_max;
  s.primitives = internal::primitives_through(pts, source);
  s.start = *s.primitives.front().start;
  s.initial_speed = s.primitives.front().v_max.value_or(s.v_max);  // the limit where it starts
  return s;
}

}  // namespace calmride::scenarios
