#pragma once
// The planning NLP's parts: per segment k, an objective term c_k and the filter
// updates next_r (the dynamics rows x_{k+1,r} - next_r = 0), each with its
// gradient and Hessian on the segment's local variables
//   z = [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}, then states() filter states at k].
// y_{-1} is not a variable (the waypoint before station 0 is fixed); it enters as 0.
// MS and MA are two term sets; PlanningProblem places their blocks into its
// fixed sparsity pattern and knows nothing of either objective.
#include "calmride/planner/problem.hpp"

#include "internal/segment.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace calmride::planner::internal {

constexpr int kKinematicVariables = 5;  // y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}

// Where one segment's derivatives go (sizes L, L*L, states*L, states*L*L; row-major).
struct SegmentBlocks {
  double* cost;
  double* cost_gradient;
  double* cost_hessian;
  double* next;
  double* next_gradient;
  double* next_hessian;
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
  virtual void derivatives(int k, const double* z, const SegmentBlocks& out) const = 0;
  // Terminal cost sum_b s_b^T Q_b s_b on the last station's states, s_b = states (2b, 2b+1).
  virtual const std::vector<Eigen::Matrix2d>& terminal_blocks() const = 0;

 protected:
  // Segment k's kinematics from its local z (double or Jet).
  template <class T>
  SegmentKinematics<T> kinematics(int k, const T* z) const {
    const auto kk = static_cast<std::size_t>(k);
    auto point = [&](std::size_t station, const T& y, T out[2]) {
      out[0] = setup_.centres[station].x() + y * setup_.normals[station].x();
      out[1] = setup_.centres[station].y() + y * setup_.normals[station].y();
    };
    T p_prev[2], p0[2], p1[2];
    if (k == 0) {
      p_prev[0] = T(setup_.previous_point.x());
      p_prev[1] = T(setup_.previous_point.y());
    } else {
      point(kk - 1, z[0], p_prev);
    }
    point(kk, z[1], p0);
    point(kk + 1, z[2], p1);
    return segment_kinematics(p_prev, p0, p1, z[3], z[4]);
  }

  const ProblemSetup& setup_;  // owned by the problem; read at every evaluation (weight may change)
};

// MS: c_k = (a_xw^2 + a_yw^2) dt + W dt with the band-pass outputs after the
// step, four filter states, and the zero-input tail as the terminal cost.
// MA: c_k = (a_x^2 + a_y^2) dt + W dt, no states.
std::unique_ptr<SegmentTerms> make_terms(const ProblemSetup& setup);

}  // namespace calmride::planner::internal
