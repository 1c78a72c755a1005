#pragma once
// LDL^T of a symmetric banded matrix without pivoting (1x1 pivots in the given
// order), with the inertia of the factorised matrix read from D (Sylvester's law).
// An interior-point KKT matrix [H + dw I, J^T; J, -dc I] ordered stage by stage
// is banded; the caller raises dw (or dc) until the inertia is right.
// Storage is allocated once per size and bandwidth; factor() and solve() allocate nothing.
#include <Eigen/Core>

namespace calmride::planner {

struct Inertia {
  int positive = 0, negative = 0, zero = 0;
};

class BandedLdlt {
 public:
  BandedLdlt() = default;
  BandedLdlt(int size, int half_bandwidth) { resize(size, half_bandwidth); }
  void resize(int size, int half_bandwidth);

  int size() const { return n_; }
  int half_bandwidth() const { return b_; }
  // The lower band: entry (i, j), j <= i <= j + b. Write the matrix, then factor().
  void set_zero() { band_.setZero(); }
  double& at(int i, int j) { return band_(i - j, j); }
  double at(int i, int j) const { return band_(i - j, j); }

  // Factors in place. A pivot with |d| <= zero_pivot * (largest |entry| of its row and column)
  // counts as zero; the factor is then unusable, but the inertia still says why.
  Inertia factor(double zero_pivot = 1e-14);
  // Solves in place with the last factorisation (x: size() values).
  void solve(double* x) const;
  void solve(Eigen::VectorXd& x) const { solve(x.data()); }
  // y = A x with the matrix as written before factor() (kept in a copy).
  void multiply(const double* x, double* y) const;

 private:
  int n_ = 0, b_ = 0;
  Eigen::MatrixXd band_;      // (b + 1) x n: column j holds A(j..j+b, j); after factor(): D on row 0, L below
  Eigen::MatrixXd original_;  // the matrix as written, for multiply()
  Eigen::VectorXd magnitude_; // per index: largest |entry| of its row and column
};

}  // namespace calmride::planner
