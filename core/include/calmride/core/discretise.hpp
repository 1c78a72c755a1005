#pragma once
// Exact zero-order-hold discretisation of x' = A x + B u over a step dt:
// x_next = Phi x + Gamma u with [[Phi, Gamma], [0, I]] = exp([[A, B], [0, 0]] dt).
#include <Eigen/Core>

namespace calmride::core {

struct DiscreteSystem {
  Eigen::MatrixXd phi;    // n x n
  Eigen::MatrixXd gamma;  // n x m
};

// a: n x n, b: n x m; dt in the units of A's time base (s).
DiscreteSystem zero_order_hold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double dt);

}  // namespace calmride::core
