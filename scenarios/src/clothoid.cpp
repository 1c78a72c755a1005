#include "clothoid.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::scenarios::internal {
namespace {

// Heading change per quadrature piece, rad: with at most this much turning the
// 8-point rule integrates cos and sin of a quadratic heading to ~1e-15 relative.
constexpr double kMaxTurnPerPiece = 0.25;

}  // namespace

Pose2 advance(const Pose2& start, double curvature, double curvature_rate, double u) {
  Pose2 end = start;
  end.heading = start.heading + curvature * u + 0.5 * curvature_rate * u * u;
  if (curvature_rate == 0.0 && std::abs(curvature) < 1e-12) {
    end.x += u * std::cos(start.heading);
    end.y += u * std::sin(start.heading);
  } else if (curvature_rate == 0.0) {
    end.x += (std::sin(end.heading) - std::sin(start.heading)) / curvature;
    end.y -= (std::cos(end.heading) - std::cos(start.heading)) / curvature;
  } else {
    // |curvature| along the piece is at most the larger of its end values.
    const double turning = std::max(std::abs(curvature), std::abs(curvature + curvature_rate * u)) * std::abs(u);
    const int pieces = std::max(1, static_cast<int>(std::ceil(turning / kMaxTurnPerPiece)));
    const auto tangent = [&](double v) {
      const double theta = start.heading + curvature * v + 0.5 * curvature_rate * v * v;
      return Eigen::Vector2d(std::cos(theta), std::sin(theta));
    };
    const Eigen::Vector2d d = gauss_legendre(tangent, 0.0, u, pieces);
    end.x += d.x();
    end.y += d.y();
  }
  return end;
}

}  // namespace calmride::scenarios::internal
