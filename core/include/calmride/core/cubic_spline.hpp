#pragma once
// A clamped cubic spline of one coordinate over strictly increasing knots: C2,
// its second derivatives at the knots from the tridiagonal continuity system
// (diagonally dominant: Thomas algorithm). It reproduces any cubic polynomial
// given that polynomial's end slopes.
#include <cstddef>
#include <vector>

namespace calmride::core {

class CubicSpline {
 public:
  // values[i] at knots[i] (at least two knots), first derivatives d0 and dn at the ends.
  CubicSpline(std::vector<double> knots, std::vector<double> values, double d0, double dn);
  // Value, first and second derivative on knot interval i at t in [0, knots[i+1] - knots[i]].
  void at(std::size_t interval, double t, double& value, double& first, double& second) const;
  // The value at x, clamped to the knots' range.
  double operator()(double x) const;
  const std::vector<double>& knots() const { return knots_; }

 private:
  std::vector<double> knots_, values_, second_;
};

}  // namespace calmride::core
