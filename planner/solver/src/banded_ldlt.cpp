#include "calmride/planner/banded_ldlt.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// factor() and solve() are compiled twice, for AVX2 and for the baseline, and the
// CPU picks at load time. Without FMA (AVX2 does not imply it) both run the same
// IEEE operations in the same order: the factors are bit for bit the same, AVX2's
// are 8 % faster on the hardest receding-horizon step (docs/PERFORMANCE.md).
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define CALMRIDE_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CALMRIDE_VECTOR_CLONES
#endif

namespace calmride::planner {

void BandedLdlt::resize(int size, int half_bandwidth) {
  if (size < 0 || half_bandwidth < 0) throw std::invalid_argument("BandedLdlt: negative size or bandwidth");
  n_ = size;
  b_ = std::min(half_bandwidth, std::max(size - 1, 0));
  B_ = b_;
  pair_.assign(static_cast<std::size_t>(n_), 0);
  band_.setZero(B_ + 1, n_);
  p_.setZero(B_ + 1), q_.setZero(B_ + 1);
  extent_.assign(static_cast<std::size_t>(n_), 0);
}

void BandedLdlt::set_pairs(const std::vector<char>& pair_start) {
  if (pair_start.size() != static_cast<std::size_t>(n_))
    throw std::invalid_argument("BandedLdlt: pairs need one flag per row");
  bool any = false;
  for (int j = 0; j < n_; ++j)
    if (pair_start[static_cast<std::size_t>(j)]) {
      if (j + 1 >= n_ || (j > 0 && pair_start[static_cast<std::size_t>(j - 1)]))
        throw std::invalid_argument("BandedLdlt: a 2x2 pivot must fit and not overlap another");
      any = true;
    }
  pair_ = pair_start;
  B_ = any ? std::min(b_ + 1, std::max(n_ - 1, 0)) : b_;
  band_.setZero(B_ + 1, n_);
  p_.setZero(B_ + 1), q_.setZero(B_ + 1);
  extent_.assign(static_cast<std::size_t>(n_), 0);
}

CALMRIDE_VECTOR_CLONES Inertia BandedLdlt::factor(double zero_pivot) {
  // A pivot is zero when tiny against the entries of its own rows and columns
  // (a global scale would call legitimate pivots zero next to a large barrier term).
  magnitude_.setZero(n_);
  for (int j = 0; j < n_; ++j)
    for (int r = 0; r <= std::min(B_, n_ - 1 - j); ++r) {
      const double a = std::abs(band_(r, j));
      magnitude_(j) = std::max(magnitude_(j), a);
      magnitude_(j + r) = std::max(magnitude_(j + r), a);
    }
  Inertia inertia;
  // Right-looking. A 1x1 pivot at j gives d_j and l(j+1..j+B, j) and updates
  // a_ik -= l_ij d_j l_kj; a 2x2 pivot D at (j, j+1) keeps D's off-diagonal in
  // band(1, j), gives [l_ij l_i,j+1] = [a_ij a_i,j+1] D^-1 for i >= j + 2 and
  // updates a_ik -= l_ij a_kj + l_i,j+1 a_k,j+1.
  for (int j = 0; j < n_;) {
    if (pair_[static_cast<std::size_t>(j)]) {
      const double a = band_(0, j), b = band_(1, j), c = band_(0, j + 1);
      const double det = a * c - b * b;
      const double scale = std::max(magnitude_(j), magnitude_(j + 1));
      if (!(std::abs(det) > zero_pivot * scale * scale)) {
        inertia.zero += 1;
        band_(0, j) = band_(0, j + 1) = band_(1, j) = 0.0;
        extent_[static_cast<std::size_t>(j)] = extent_[static_cast<std::size_t>(j + 1)] = 0;
        j += 2;
        continue;
      }
      if (det < 0.0)
        inertia.positive += 1, inertia.negative += 1;
      else
        (a > 0.0 ? inertia.positive : inertia.negative) += 2;
      const double i00 = c / det, i01 = -b / det, i11 = a / det;
      int last = std::min(B_, n_ - 1 - j);  // rows j + 2 .. j + last
      double* c0 = &band_(0, j);
      double* c1 = &band_(0, j + 1);
      while (last >= 2 && c0[last] == 0.0 && c1[last - 1] == 0.0) --last;  // the columns' profile
      extent_[static_cast<std::size_t>(j)] = extent_[static_cast<std::size_t>(j + 1)] = last;
      for (int r = 2; r <= last; ++r) {  // [p q] = rows j + r of the pair's columns; l = [p q] D^-1
        const double p = c0[r], q = c1[r - 1];
        p_[r] = p, q_[r] = q;
        c0[r] = p * i00 + q * i01;
        c1[r - 1] = p * i01 + q * i11;
      }
      for (int s = 2; s <= last; ++s) {  // column k = j + s: a_ik -= l_ij p_k + l_i,j+1 q_k, i = j + r >= k
        const double pk = p_[s], qk = q_[s];
        double* __restrict__ target = &band_(0, j + s);  // another column than c0, c1: no overlap
        const double* __restrict__ l0 = c0;
        const double* __restrict__ l1 = c1;
        for (int r = s; r <= last; ++r) target[r - s] -= l0[r] * pk + l1[r - 1] * qk;
      }
      j += 2;
      continue;
    }
    const double d = band_(0, j);
    if (!(std::abs(d) > zero_pivot * magnitude_(j))) {  // also catches NaN
      ++inertia.zero;
      band_(0, j) = 0.0;
      extent_[static_cast<std::size_t>(j)] = 0;
      ++j;
      continue;  // the factor is unusable; carry on only to count the rest
    }
    (d > 0.0 ? inertia.positive : inertia.negative) += 1;
    int last = std::min(B_, n_ - 1 - j);
    double* col = &band_(0, j);
    while (last >= 1 && col[last] == 0.0) --last;  // the column's profile: below it nothing changes
    extent_[static_cast<std::size_t>(j)] = last;
    for (int r = 1; r <= last; ++r) col[r] /= d;
    for (int c = 1; c <= last; ++c) {
      const double f = col[c] * d;
      if (f == 0.0) continue;
      double* __restrict__ target = &band_(0, j + c);  // column j + c, rows j + c .. j + c + B
      const double* __restrict__ l = col;
      for (int r = c; r <= last; ++r) target[r - c] -= l[r] * f;
    }
    ++j;
  }
  return inertia;
}

CALMRIDE_VECTOR_CLONES void BandedLdlt::solve(double* x) const {
  for (int j = 0; j < n_;) {  // L y = x
    const int last = extent_[static_cast<std::size_t>(j)];
    const double* c0 = &band_(0, j);
    if (pair_[static_cast<std::size_t>(j)]) {
      const double* c1 = &band_(0, j + 1);
      const double x0 = x[j], x1 = x[j + 1];
      for (int r = 2; r <= last; ++r) x[j + r] -= c0[r] * x0 + c1[r - 1] * x1;
      j += 2;
    } else {
      const double xj = x[j];
      for (int r = 1; r <= last; ++r) x[j + r] -= c0[r] * xj;
      ++j;
    }
  }
  for (int j = 0; j < n_;) {  // D z = y
    if (pair_[static_cast<std::size_t>(j)]) {
      const double a = band_(0, j), b = band_(1, j), c = band_(0, j + 1), det = a * c - b * b;
      const double x0 = x[j], x1 = x[j + 1];
      x[j] = det != 0.0 ? (c * x0 - b * x1) / det : 0.0;
      x[j + 1] = det != 0.0 ? (a * x1 - b * x0) / det : 0.0;
      j += 2;
    } else {
      x[j] = band_(0, j) != 0.0 ? x[j] / band_(0, j) : 0.0;
      ++j;
    }
  }
  for (int j = n_ - 1; j >= 0; --j) {  // L^T x = z
    const bool second_of_pair = j > 0 && pair_[static_cast<std::size_t>(j - 1)];
    const int first = second_of_pair ? 1 : pair_[static_cast<std::size_t>(j)] ? 2 : 1;
    // A pair's extent counts from its first column: the second column's reaches one row less.
    const int last = extent_[static_cast<std::size_t>(j)] - (second_of_pair ? 1 : 0);
    const double* col = &band_(0, j);
    double sum = x[j];
    for (int r = first; r <= last; ++r) sum -= col[r] * x[j + r];
    x[j] = sum;
  }
}

}  // namespace calmride::planner
