#pragma once
// LDL^T of a symmetric banded matrix without pivoting: 1x1 pivots in the given
// order, and 2x2 pivots at positions fixed in advance (set_pairs), with the
// inertia of the matrix read from D (Sylvester's law). An interior-point KKT
// matrix [H + dw I, J^T; J, -dc I] ordered stage by stage is banded; pairing
// each dynamics row with the state it defines makes every such 2x2 block
// [h 1; 1 0] non-singular whatever h is. The caller raises dw (or dc) until the inertia is right.
// Storage is allocated once per size and bandwidth; factor() and solve() allocate nothing.
#include <Eigen/Core>

#include <vector>

namespace calmride::planner {

struct Inertia {
  int positive = 0, negative = 0, zero = 0;
};

class BandedLdlt {
 public:
  BandedLdlt() = default;
  BandedLdlt(int size, int half_bandwidth) { resize(size, half_bandwidth); }
  // With pairs the factor needs one more band row than the matrix: give the matrix's bandwidth.
  void resize(int size, int half_bandwidth);
  // pair_start[j] != 0: rows/columns j and j + 1 form one 2x2 pivot (j + 1 < size, no overlaps).
  void set_pairs(const std::vector<char>& pair_start);

  int size() const { return n_; }
  int half_bandwidth() const { return b_; }  // of the matrix (the factor's storage has one more with pairs)
  // The lower band: entry (i, j), j <= i <= j + b. Write the matrix, then factor().
  void set_zero() { band_.setZero(); }
  double& at(int i, int j) { return band_(i - j, j); }
  double at(int i, int j) const { return band_(i - j, j); }
  int storage_rows() const {
    return static_cast<int>(band_.rows());
  }  // band entry (i, j) at j * storage_rows() + i - j

  // Factors in place. A pivot with |d| <= zero_pivot * (largest |entry| of its row and column)
  // counts as zero; the factor is then unusable, but the inertia still says why.
  Inertia factor(double zero_pivot = 1e-14);
  // Solves in place with the last factorisation (x: size() values).
  void solve(double* x) const;
  void solve(Eigen::VectorXd& x) const { solve(x.data()); }

 private:
  int n_ = 0, b_ = 0, B_ = 0;  // B_: factor bandwidth, b_ + 1 with pairs
  std::vector<char> pair_;
  Eigen::MatrixXd band_;       // (b + 1) x n: column j holds A(j..j+b, j); after factor(): D on row 0, L below
  Eigen::VectorXd magnitude_;  // per index: largest |entry| of its row and column
  Eigen::VectorXd p_, q_;      // a 2x2 pivot's columns before scaling
  std::vector<int> extent_;    // per column: last non-zero row offset of L (a pair: of its first column)
};

}  // namespace calmride::planner
