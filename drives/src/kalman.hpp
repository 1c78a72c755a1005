#pragma once
// The linear Kalman filter of one axis used by the reconstruction.
namespace calmride::drives::internal {

// One axis: position and velocity driven by a measured acceleration.
class Kalman1D {
 public:
  Kalman1D(double position, double velocity, double position_var, double velocity_var);
  void predict(double acceleration, double dt, double accel_var);
  void update(double measured_position, double measurement_var);
  double position() const { return x_[0]; }
  double velocity() const { return x_[1]; }
  double covariance(int i, int j) const { return p_[i][j]; }

 private:
  double x_[2];
  double p_[2][2];
};

}  // namespace calmride::drives::internal
