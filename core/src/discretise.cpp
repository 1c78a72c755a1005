#include "calmride/core/discretise.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace calmride::core {

DiscreteSystem zero_order_hold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double dt) {
  const Eigen::Index n = a.rows(), m = b.cols();
  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + m, n + m);
  augmented.topLeftCorner(n, n) = a * dt;
  augmented.topRightCorner(n, m) = b * dt;
  const Eigen::MatrixXd e = augmented.exp();  // scaling and squaring with a Pade approximant
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m)};
}

}  // namespace calmride::core
