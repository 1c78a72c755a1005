#include "internal/terms.hpp"

#include "internal/jet.hpp"

#include <algorithm>

namespace calmride::planner::internal {
namespace {

// MA: every quantity as a Jet over the five kinematic variables.
class AccelerationTerms final : public SegmentTerms {
 public:
  using SegmentTerms::SegmentTerms;
  int states() const override { return 0; }
  void initial_states(double*) const override {}
  const std::vector<Eigen::Matrix2d>& terminal_blocks() const override { return no_terminal_; }

  void values(int k, const double* z, double& cost, double*) const override { cost = term(k, z); }

  void derivatives(int k, const double* z, const SegmentBlocks& out) const override {
    using J = Jet<kKinematicVariables>;
    J zj[kKinematicVariables];
    for (int i = 0; i < kKinematicVariables; ++i) zj[i].v = z[i], zj[i].g(i) = 1.0;
    const J cost = term(k, zj);
    *out.cost = cost.v;
    std::copy(cost.g.data(), cost.g.data() + kKinematicVariables, out.cost_gradient);
    std::copy(cost.h.data(), cost.h.data() + kKinematicVariables * kKinematicVariables, out.cost_hessian);
  }

 private:
  template <class T>
  T term(int k, const T* z) const {
    const auto s = kinematics(k, z);
    return (s.ax * s.ax + s.ay * s.ay) * s.dt + setup_.weight * s.dt;
  }
  std::vector<Eigen::Matrix2d> no_terminal_;
};

// MS: the filters are lifted into the problem as states [lon 0, lon 1, lat 0, lat 1].
class FilteredAccelerationTerms final : public SegmentTerms {
 public:
  explicit FilteredAccelerationTerms(const ProblemSetup& setup)
      : SegmentTerms(setup),
        filters_{setup.comfort.longitudinal_filter(), setup.comfort.lateral_filter()},
        terminal_{tail_quadratic_form(filters_[0], setup.comfort.tail_step, setup.comfort.tail_steps()),
                  tail_quadratic_form(filters_[1], setup.comfort.tail_step, setup.comfort.tail_steps())} {}

  int states() const override { return kStates; }
  const std::vector<Eigen::Matrix2d>& terminal_blocks() const override { return terminal_; }
  void initial_states(double* out) const override {
    for (int c = 0; c < 2; ++c) {
      out[c] = setup_.initial_states.longitudinal(c);
      out[2 + c] = setup_.initial_states.lateral(c);
    }
  }

  void values(int k, const double* z, double& cost, double* next) const override {
    const auto s = kinematics(k, z);
    filters_[0].step(z + 5, s.ax, s.dt, next);
    filters_[1].step(z + 7, s.ay, s.dt, next + 2);
    cost = (next[0] * next[0] + next[2] * next[2]) * s.dt + setup_.weight * s.dt;
  }

  // The kinematics (d, dpsi, a, dt) depend on the five kinematic variables only,
  // and each filter update
  //   next_i = sum_m (M_m(i,:) x + G_m(i) u) e_m - sum_m G_m(i) u,   e_m = exp(l_m dt)
  // is linear in that axis's two states x. So the kinematics run as Jet<5>, and
  // each next_i is assembled on the 9 local variables by hand: its z-block from a
  // Jet<5>, its gradient in x_j from sum_m M_m(i,j) e_m, the z-x cross block from
  // that sum's gradient, and a zero x-x block. Five times cheaper than a Jet<9>
  // pass; tests/test_problem.cpp checks every entry against finite differences.
  void derivatives(int k, const double* z, const SegmentBlocks& out) const override {
    using J5 = Jet<kKinematicVariables>;
    using J9 = Jet<kKinematicVariables + kStates>;
    auto embed = [](const J5& a) {
      J9 r(a.v);
      r.g.head<5>() = a.g;
      r.h.topLeftCorner<5, 5>() = a.h;
      return r;
    };
    J5 zj[kKinematicVariables];
    for (int i = 0; i < kKinematicVariables; ++i) zj[i].v = z[i], zj[i].g(i) = 1.0;
    const auto s = kinematics(k, zj);

    J9 next[kStates];
    for (int axis = 0; axis < 2; ++axis) {
      const BandPassFilter& f = filters_[axis];
      const J5& u = axis == 0 ? s.ax : s.ay;
      const double x0 = z[5 + 2 * axis], x1 = z[6 + 2 * axis];
      const J5 e[2] = {exp(f.eigenvalue(0) * s.dt), exp(f.eigenvalue(1) * s.dt)};
      for (int i = 0; i < 2; ++i) {
        J5 value(0.0);
        for (int m = 0; m < 2; ++m) {
          const double c = f.mode(m)(i, 0) * x0 + f.mode(m)(i, 1) * x1;
          value = value + c * e[m] + f.input_mode(m)(i) * ((e[m] - 1.0) * u);
        }
        J9& r = next[2 * axis + i];
        r = embed(value);
        for (int j = 0; j < 2; ++j) {
          const J5 d = f.mode(0)(i, j) * e[0] + f.mode(1)(i, j) * e[1];  // d next_i / d x_j
          const int col = 5 + 2 * axis + j;
          r.g(col) = d.v;
          r.h.block<5, 1>(0, col) = d.g;
          r.h.block<1, 5>(col, 0) = d.g.transpose();
        }
      }
    }
    const J9 dt = embed(s.dt);
    const J9 cost = (next[0] * next[0] + next[2] * next[2]) * dt + setup_.weight * dt;
    constexpr int L = kKinematicVariables + kStates;
    *out.cost = cost.v;
    std::copy(cost.g.data(), cost.g.data() + L, out.cost_gradient);
    std::copy(cost.h.data(), cost.h.data() + L * L, out.cost_hessian);
    for (int r = 0; r < kStates; ++r) {
      out.next[r] = next[r].v;
      std::copy(next[r].g.data(), next[r].g.data() + L, out.next_gradient + r * L);
      std::copy(next[r].h.data(), next[r].h.data() + L * L, out.next_hessian + r * L * L);
    }
  }

 private:
  static constexpr int kStates = 4;
  BandPassFilter filters_[2];
  std::vector<Eigen::Matrix2d> terminal_;
};

}  // namespace

std::unique_ptr<SegmentTerms> make_terms(const ProblemSetup& setup) {
  if (setup.objective == Objective::ms) return std::make_unique<FilteredAccelerationTerms>(setup);
  return std::make_unique<AccelerationTerms>(setup);
}

}  // namespace calmride::planner::internal
