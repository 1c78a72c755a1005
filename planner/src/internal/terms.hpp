#pragma once
// The planning NLP's parts: per segment k, an objective term c_k and the filter
// updates next_r (the dynamics rows x_{k+1,r} - next_r = 0), each with its
// gradient and Hessian on the segment's local variables
//   z = [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}, then states() filter states at k].
// y_{-1} is not a variable (the waypoint before station 0 is fixed); it enters as 0.
// MS and MA are two term sets; PlanningProblem places their blocks into its
// fixed sparsity pattern and knows nothing of either objective.
#include "calmride/planner/problem.hpp"

#include "internal/jet.hpp"
#include "internal/segment.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace calmride::planner::internal {

constexpr int kKinematicVariables = 5;  // y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}

// A segment's accelerations and duration with exact first and second
// derivatives over its five kinematic variables z5 = [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}].
struct SegmentJets {
  Jet<kKinematicVariables> ax, ay, dt;
};

class SegmentTerms {
 public:
  explicit SegmentTerms(const ProblemSetup& setup) : setup_(setup) {}
  virtual ~SegmentTerms() = default;
  SegmentTerms(const SegmentTerms&) = delete;
  SegmentTerms& operator=(const SegmentTerms&) = delete;

  virtual int states() const = 0;  // filter states per station, = dynamics rows per segment
  int local_size() const { return kKinematicVariables + states(); }
  // Fixed filter states at station 0 (states() values).
  virtual void initial_states(double* out) const = 0;
  virtual void values(int k, const double* z, double& cost, double* next) const = 0;
  // Segment k's jets. Computed once per point: both derivative passes take them.
  SegmentJets jets(int k, const double* z) const;
  // c_k and next_r with their gradients on z (sizes L and states() x L, row-major).
  virtual void first_derivatives(const double* z, const SegmentJets& j, double& cost, double* cost_gradient,
                                 double* next, double* next_gradient) const = 0;
  // The segment's block of the Lagrangian's Hessian, sigma Hess c_k - sum_r lambda_r Hess next_r
  // (the rows are x_{k+1,r} - next_r), on z: L x L, row-major, both triangles.
  virtual void lagrangian_hessian(const double* z, const SegmentJets& j, double sigma, const double* lambda,
                                  double* out) const = 0;
  // Terminal cost sum_b s_b^T Q_b s_b on the last station's states, s_b = states (2b, 2b+1).
  virtual const std::vector<Eigen::Matrix2d>& terminal_blocks() const = 0;
  // Segment k's kinematics from its local z (values only).
  SegmentKinematics<double> kinematics(int k, const double* z) const;

 protected:
  const ProblemSetup& setup_;  // owned by the problem; read at every evaluation (weight may change)
};

// MS: c_k = (a_xw^2 + a_yw^2) dt + W dt with the band-pass outputs after the
// step, four filter states, and the zero-input tail as the terminal cost.
// MA: c_k = (a_x^2 + a_y^2) dt + W dt, no states.
std::unique_ptr<SegmentTerms> make_terms(const ProblemSetup& setup);

}  // namespace calmride::planner::internal
