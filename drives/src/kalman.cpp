#include "kalman.hpp"

namespace calmride::drives::internal {

Kalman1D::Kalman1D(double position, double velocity, double position_var, double velocity_var)
    : x_{position, velocity} {
  p_[0][0] = position_var, p_[0][1] = p_[1][0] = 0.0, p_[1][1] = velocity_var;
}

void Kalman1D::predict(double a, double dt, double q) {
  // x' = F x + G a with F = [[1, dt], [0, 1]], G = [dt^2/2, dt]; P' = F P F^T + G G^T q.
  x_[0] += x_[1] * dt + 0.5 * a * dt * dt;
  x_[1] += a * dt;
  const double p00 = p_[0][0] + dt * (p_[1][0] + p_[0][1]) + dt * dt * p_[1][1];
  const double p01 = p_[0][1] + dt * p_[1][1];
  const double p11 = p_[1][1];
  const double g0 = 0.5 * dt * dt, g1 = dt;
  p_[0][0] = p00 + g0 * g0 * q;
  p_[0][1] = p_[1][0] = p01 + g0 * g1 * q;
  p_[1][1] = p11 + g1 * g1 * q;
}

void Kalman1D::update(double z, double r) {
  const double s = p_[0][0] + r;
  const double k0 = p_[0][0] / s, k1 = p_[1][0] / s;
  const double innovation = z - x_[0];
  x_[0] += k0 * innovation;
  x_[1] += k1 * innovation;
  const double p00 = (1.0 - k0) * p_[0][0], p01 = (1.0 - k0) * p_[0][1], p11 = p_[1][1] - k1 * p_[0][1];
  p_[0][0] = p00, p_[0][1] = p_[1][0] = p01, p_[1][1] = p11;
}

}  // namespace calmride::drives::internal
