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
// Constraints: the dynamics rows (MS), then the optional end row y_{N-2} = y_{N-1}.
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/kinematics.hpp"
#include "calmride/planner/nlp.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace calmride::planner {
enum class Objective { ms, ma };
const char* to_string(Objective objective);

// Optional limits that make a plan drivable by construction; 0 = off (the paper's problem).
struct PlanConstraints {
  double max_accel = 0.0;  // m/s^2: sqrt(a_x^2 + a_y^2) <= max_accel on every segment (a friction circle)
  double max_ax = 0.0;     // m/s^2: |a_x| <= max_ax on every segment
  double max_ay = 0.0;     // m/s^2: |a_y| <= max_ay on every segment
  int rows() const { return (max_accel > 0.0) + (max_ax > 0.0) + (max_ay > 0.0); }  // per segment
};

struct ProblemSetup {
  // Per station (size N >= 2): centre point and unit left normal (world, m).
  std::vector<Eigen::Vector2d> centres, normals;
  std::vector<double> y_lo, y_hi, v_lo, v_hi;                // bounds; equal bounds fix a value
  std::vector<double> centre_curvature;                      // 1/m, used for the initial guess only
  Eigen::Vector2d previous_point = Eigen::Vector2d::Zero();  // waypoint before station 0
  Objective objective = Objective::ms;
  KinematicsModel kinematics = KinematicsModel::paper;  // how a_y follows from the waypoints (kinematics.hpp)
  double weight = 1.0;                                  // W, on travel time (m^2/s^4, as D / T)
  ComfortSettings comfort;
  FilterStates initial_states;  // filter states at station 0 (fixed)
  // Adds the constraint y_{N-2} - y_{N-1} = 0: the last segment parallel to the
  // lane with a free final offset (a fixed one is set through the bounds).
  bool equal_last_offsets = false;
  PlanConstraints constraints;
  // s^2: adds jerk_weight * sum_k |a_{k+1} - a_k|^2 / ((dt_k + dt_{k+1}) / 2) to J, the integral
  // of the squared jerk of the plain accelerations (a = (a_x, a_y) per segment): what the
  // band-pass weighting of MS does not see (docs/PLANNER.md).
  double jerk_weight = 0.0;
};

class PlanningProblem final : public Nlp {
 public:
  explicit PlanningProblem(ProblemSetup setup);
  ~PlanningProblem() override;
  PlanningProblem(PlanningProblem&&) noexcept;
  PlanningProblem& operator=(PlanningProblem&&) noexcept;

  int num_variables() const override { return stride_ * stations_; }
  // Rows: the dynamics (states per segment), the end row, then the limit rows (limit_rows() per segment).
  int num_constraints() const override { return (stride_ - 2 + limit_rows_) * (stations_ - 1) + end_rows_; }
  void bounds(Eigen::VectorXd& x_lo, Eigen::VectorXd& x_hi, Eigen::VectorXd& g_lo,
              Eigen::VectorXd& g_hi) const override;
  Eigen::VectorXd initial_guess() const override;
  const std::vector<MatrixEntry>& jacobian_structure() const override;
  const std::vector<MatrixEntry>& hessian_structure() const override;

  void set_point(const double* x) override;
  double objective() override;
  void gradient(double* grad) override;
  void constraints(double* g) override;
  void jacobian(double* values) override;
  void hessian(double sigma, const double* lambda, double* values) override;
  std::vector<int> variable_stages() const override;    // the station of each variable
  std::vector<int> defined_variables() const override;  // dynamics row (k, r) defines state r at k + 1

  // Layout helpers.
  int stations() const { return stations_; }
  int y_index(int k) const { return stride_ * k; }
  int v_index(int k) const { return stride_ * k + 1; }
  // MS: axis 0 = longitudinal, 1 = lateral; component 0 is the filter output.
  int state_index(int k, int axis, int component) const { return stride_ * k + 2 + 2 * axis + component; }
  int limit_rows() const { return limit_rows_; }
  int end_row() const { return end_rows_ ? (stride_ - 2) * (stations_ - 1) : -1; }  // -1 without one
  int limit_row(int k, int c) const { return (stride_ - 2) * (stations_ - 1) + end_rows_ + limit_rows_ * k + c; }
  const ProblemSetup& setup() const;
  // Fills the filter states of `x` by simulating the filters along its y and v
  // (makes the dynamics constraints hold exactly). No-op for MA.
  void complete_states(Eigen::VectorXd& x) const;
  // Waypoints and speeds of a point.
  std::vector<Eigen::Vector2d> waypoints(const Eigen::VectorXd& x) const;
  std::vector<double> speeds(const Eigen::VectorXd& x) const;
  void set_weight(double weight);

 private:
  void add_limit_hessians(int k, const double* lambda, double* block) const;
  struct Assembly;  // term set, sparsity placement and per-iterate caches (problem.cpp)
  std::unique_ptr<Assembly> assembly_;
  int stations_, stride_;  // stride_: variables per station, 2 + filter states
  int end_rows_ = 0;       // 1 with equal_last_offsets
  int limit_rows_ = 0;     // limit rows per segment
};

}  // namespace calmride::planner
