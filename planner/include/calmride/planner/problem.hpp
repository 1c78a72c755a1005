#pragma once
// The motion-planning NLP (the paper's Section II.B-C) over N stations.
//
// Variables, per station k (stride 2 for MA, 6 for MS):
//   [y_k, v_k]                                  lateral offset (m, +left), speed (m/s)
//   [x_lon,k (2), x_lat,k (2)]                  MS only: band-pass filter states
// Lifting the filter states into the problem (with x_{k+1} = Phi(dt_k) x_k +
// Gamma(dt_k) a_k as equality constraints) keeps every function local to one
// segment, so the Jacobian and the Hessian are banded (docs/PLANNER.md).
// Objective: sum_k c_k + tail, c_k = (a_xw,k^2 + a_yw,k^2) dt_k + W dt_k (MS) or
// (a_x,k^2 + a_y,k^2) dt_k + W dt_k (MA); tail = x_lon^T Q_lon x_lon + x_lat^T Q_lat x_lat
// at the last station (MS). Fixed quantities are variables with equal bounds.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/nlp.hpp"

#include <Eigen/Core>

#include <vector>

namespace calmride::planner {
namespace internal {
template <class T> struct SegmentKinematics;
}

enum class Objective { ms, ma };
const char* to_string(Objective objective);

struct ProblemSetup {
  // Per station (size N >= 2): centre point and unit left normal (world, m).
  std::vector<Eigen::Vector2d> centres, normals;
  std::vector<double> y_lo, y_hi, v_lo, v_hi;  // bounds; equal bounds fix a value
  std::vector<double> centre_curvature;        // 1/m, used for the initial guess only
  Eigen::Vector2d previous_point = Eigen::Vector2d::Zero();  // waypoint before station 0
  Objective objective = Objective::ms;
  double weight = 1.0;  // W, on travel time (m^2/s^4, as D / T)
  ComfortSettings comfort;
  FilterStates initial_states;  // filter states at station 0 (fixed)
};

class PlanningProblem final : public Nlp {
 public:
  explicit PlanningProblem(ProblemSetup setup);

  int num_variables() const override { return stride_ * stations_; }
  int num_constraints() const override { return objective_ == Objective::ms ? 4 * (stations_ - 1) : 0; }
  void bounds(Eigen::VectorXd& x_lo, Eigen::VectorXd& x_hi, Eigen::VectorXd& g_lo, Eigen::VectorXd& g_hi) const override;
  Eigen::VectorXd initial_guess() const override;
  const std::vector<MatrixEntry>& jacobian_structure() const override { return jacobian_structure_; }
  const std::vector<MatrixEntry>& hessian_structure() const override { return hessian_structure_; }

  void set_point(const double* x) override;
  double objective() override;
  void gradient(double* grad) override;
  void constraints(double* g) override;
  void jacobian(double* values) override;
  void hessian(double sigma, const double* lambda, double* values) override;

  // Layout helpers.
  int stations() const { return stations_; }
  int y_index(int k) const { return stride_ * k; }
  int v_index(int k) const { return stride_ * k + 1; }
  // axis 0 = longitudinal, 1 = lateral; component 0 is the filter output.
  int state_index(int k, int axis, int component) const { return stride_ * k + 2 + 2 * axis + component; }
  const ProblemSetup& setup() const { return setup_; }
  // Fills the filter states of `x` by simulating the filters along its y and v
  // (makes the dynamics constraints hold exactly). No-op for MA.
  void complete_states(Eigen::VectorXd& x) const;
  // Waypoints and speeds of a point.
  std::vector<Eigen::Vector2d> waypoints(const Eigen::VectorXd& x) const;
  std::vector<double> speeds(const Eigen::VectorXd& x) const;
  void set_weight(double weight);

 private:
  template <int L> void differentiate();
  void differentiate_ms();  // MS: kinematics over 5 variables, filter terms composed by hand
  void store_derivatives(std::size_t k, int local, const double* cost_g, const double* cost_h, const double* const* next_g,
                         const double* const* next_h);
  // Segment k's kinematics from its local [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}].
  template <class T> internal::SegmentKinematics<T> kinematics(int k, const T* z) const;
  template <class T> void segment(int k, const T* z, T& cost, T next[4]) const;
  void evaluate_values();
  void resize_caches();
  double tail_value() const;

  ProblemSetup setup_;
  Objective objective_;
  int stations_, stride_, local_;  // local_: variables per segment block (5 or 9)
  BandPassFilter lon_filter_, lat_filter_;
  Eigen::Matrix2d q_lon_ = Eigen::Matrix2d::Zero(), q_lat_ = Eigen::Matrix2d::Zero();
  std::vector<int> local_index_;  // [k * local_ + i] -> global variable, -1 if constant
  std::vector<MatrixEntry> jacobian_structure_, hessian_structure_;
  std::vector<int> hessian_position_;  // [k * local_^2 + i * local_ + j] -> entry, -1 if none
  int tail_hessian_position_[2][3] = {{-1, -1, -1}, {-1, -1, -1}};  // (0,0), (1,0), (1,1) per axis

  // Per-iterate caches.
  std::vector<double> x_;
  bool have_values_ = false, have_derivatives_ = false;
  std::vector<double> cost_, next_;          // per segment: c_k, next states (4)
  std::vector<double> cost_grad_, cost_hess_;  // [k][i], [k][i][j]
  std::vector<double> next_grad_, next_hess_;  // [k][r][i], [k][r][i][j]
};

}  // namespace calmride::planner
