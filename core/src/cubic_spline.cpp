#include "calmride/core/cubic_spline.hpp"

#include <algorithm>
#include <stdexcept>

namespace calmride::core {

CubicSpline::CubicSpline(std::vector<double> knots, std::vector<double> values, double d0, double dn)
    : knots_(std::move(knots)), values_(std::move(values)) {
  const std::size_t n = values_.size();
  if (n < 2 || knots_.size() != n) throw std::invalid_argument("CubicSpline: needs at least two knots, one value each");
  std::vector<double> lower(n, 0.0), diag(n, 0.0), upper(n, 0.0), rhs(n, 0.0);
  auto h = [&](std::size_t i) { return knots_[i + 1] - knots_[i]; };
  auto slope = [&](std::size_t i) { return (values_[i + 1] - values_[i]) / h(i); };
  diag[0] = 2.0 * h(0), upper[0] = h(0), rhs[0] = 6.0 * (slope(0) - d0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    lower[i] = h(i - 1), diag[i] = 2.0 * (h(i - 1) + h(i)), upper[i] = h(i);
    rhs[i] = 6.0 * (slope(i) - slope(i - 1));
  }
  lower[n - 1] = h(n - 2), diag[n - 1] = 2.0 * h(n - 2), rhs[n - 1] = 6.0 * (dn - slope(n - 2));
  for (std::size_t i = 1; i < n; ++i) {
    const double m = lower[i] / diag[i - 1];
    diag[i] -= m * upper[i - 1];
    rhs[i] -= m * rhs[i - 1];
  }
  second_.resize(n);
  second_[n - 1] = rhs[n - 1] / diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) second_[i] = (rhs[i] - upper[i] * second_[i + 1]) / diag[i];
}

void CubicSpline::at(std::size_t i, double t, double& value, double& first, double& second) const {
  const std::vector<double>& m = second_;
  const double h = knots_[i + 1] - knots_[i], r = h - t;
  const double a = values_[i] / h - m[i] * h / 6.0, b = values_[i + 1] / h - m[i + 1] * h / 6.0;
  value = m[i] * r * r * r / (6.0 * h) + m[i + 1] * t * t * t / (6.0 * h) + a * r + b * t;
  first = -m[i] * r * r / (2.0 * h) + m[i + 1] * t * t / (2.0 * h) - a + b;
  second = m[i] * r / h + m[i + 1] * t / h;
}

double CubicSpline::operator()(double x) const {
  const double clamped = std::clamp(x, knots_.front(), knots_.back());
  const std::size_t upper =
      static_cast<std::size_t>(std::upper_bound(knots_.begin(), knots_.end(), clamped) - knots_.begin());
  const std::size_t i = std::min(upper == 0 ? 0 : upper - 1, knots_.size() - 2);
  double value, first, second;
  at(i, clamped - knots_[i], value, first, second);
  return value;
}

}  // namespace calmride::core
