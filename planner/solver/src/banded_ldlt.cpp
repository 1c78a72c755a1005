#include "calmride/planner/banded_ldlt.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace calmride::planner {

void BandedLdlt::resize(int size, int half_bandwidth) {
  if (size < 0 || half_bandwidth < 0) throw std::invalid_argument("BandedLdlt: negative size or bandwidth");
  n_ = size;
  b_ = std::min(half_bandwidth, std::max(size - 1, 0));
  band_.setZero(b_ + 1, n_);
  original_.setZero(b_ + 1, n_);
}

Inertia BandedLdlt::factor(double zero_pivot) {
  original_ = band_;
  // Pivot j is zero when tiny against the entries of its own row and column
  // (a global scale would call legitimate pivots zero next to a large barrier term).
  magnitude_.setZero(n_);
  for (int j = 0; j < n_; ++j)
    for (int r = 0; r <= std::min(b_, n_ - 1 - j); ++r) {
      const double a = std::abs(band_(r, j));
      magnitude_(j) = std::max(magnitude_(j), a);
      magnitude_(j + r) = std::max(magnitude_(j + r), a);
    }
  Inertia inertia;
  // Right-looking: column j gives d_j and l_(j+1..j+b, j), then updates the
  // trailing band a_ik -= l_ij d_j l_kj (i >= k).
  for (int j = 0; j < n_; ++j) {
    const double d = band_(0, j);
    if (!(std::abs(d) > zero_pivot * magnitude_(j))) {  // also catches NaN
      ++inertia.zero;
      band_(0, j) = 0.0;
      continue;  // the factor is unusable; carry on only to count the rest
    }
    (d > 0.0 ? inertia.positive : inertia.negative) += 1;
    const int last = std::min(b_, n_ - 1 - j);
    double* col = &band_(0, j);
    for (int r = 1; r <= last; ++r) col[r] /= d;
    for (int c = 1; c <= last; ++c) {
      const double f = col[c] * d;
      if (f == 0.0) continue;
      double* target = &band_(0, j + c);  // column j + c, rows j + c .. j + c + b
      for (int r = c; r <= last; ++r) target[r - c] -= col[r] * f;
    }
  }
  return inertia;
}

void BandedLdlt::solve(double* x) const {
  for (int j = 0; j < n_; ++j) {  // L y = x
    const int last = std::min(b_, n_ - 1 - j);
    const double* col = &band_(0, j);
    const double xj = x[j];
    for (int r = 1; r <= last; ++r) x[j + r] -= col[r] * xj;
  }
  for (int j = 0; j < n_; ++j) x[j] = band_(0, j) != 0.0 ? x[j] / band_(0, j) : 0.0;  // D z = y
  for (int j = n_ - 1; j >= 0; --j) {  // L^T x = z
    const int last = std::min(b_, n_ - 1 - j);
    const double* col = &band_(0, j);
    double sum = x[j];
    for (int r = 1; r <= last; ++r) sum -= col[r] * x[j + r];
    x[j] = sum;
  }
}

void BandedLdlt::multiply(const double* x, double* y) const {
  std::fill(y, y + n_, 0.0);
  for (int j = 0; j < n_; ++j) {
    const int last = std::min(b_, n_ - 1 - j);
    const double* col = &original_(0, j);
    y[j] += col[0] * x[j];
    for (int r = 1; r <= last; ++r) {
      y[j + r] += col[r] * x[j];
      y[j] += col[r] * x[j + r];
    }
  }
}

}  // namespace calmride::planner
