#include "calmride/planner/problem.hpp"

#include "internal/names.hpp"

#include "internal/jet.hpp"
#include "internal/segment.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace calmride::planner {
namespace {
constexpr int kStates = 4;  // lon (2) + lat (2)
}

const char* to_string(Objective objective) { return core::enum_name(objective_names, objective); }

PlanningProblem::PlanningProblem(ProblemSetup setup)
    : setup_(std::move(setup)),
      objective_(setup_.objective),
      stations_(static_cast<int>(setup_.centres.size())),
      stride_(objective_ == Objective::ms ? 6 : 2),
      local_(objective_ == Objective::ms ? 9 : 5),
      lon_filter_(setup_.comfort.longitudinal_filter()),
      lat_filter_(setup_.comfort.lateral_filter()) {
  const std::size_t n = setup_.centres.size();
  if (n < 2 || setup_.normals.size() != n || setup_.y_lo.size() != n || setup_.y_hi.size() != n ||
      setup_.v_lo.size() != n || setup_.v_hi.size() != n || setup_.centre_curvature.size() != n)
    throw std::invalid_argument("ProblemSetup: per-station arrays must all have N >= 2 entries");
  for (std::size_t k = 0; k < n; ++k)
    if (!(setup_.v_lo[k] > 0.0)) throw std::invalid_argument("ProblemSetup: speed bounds must be positive");
  if (objective_ == Objective::ms) {
    q_lon_ = tail_quadratic_form(lon_filter_, setup_.comfort.tail_step, setup_.comfort.tail_steps());
    q_lat_ = tail_quadratic_form(lat_filter_, setup_.comfort.tail_step, setup_.comfort.tail_steps());
  }

  // Local blocks: [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}, (x_k lon 0, lon 1, lat 0, lat 1)].
  const int segments = stations_ - 1;
  local_index_.assign(static_cast<std::size_t>(segments * local_), -1);
  for (int k = 0; k < segments; ++k) {
    int* idx = &local_index_[static_cast<std::size_t>(k * local_)];
    idx[0] = k > 0 ? y_index(k - 1) : -1;
    idx[1] = y_index(k);
    idx[2] = y_index(k + 1);
    idx[3] = v_index(k);
    idx[4] = v_index(k + 1);
    if (objective_ == Objective::ms)
      for (int s = 0; s < kStates; ++s) idx[5 + s] = state_index(k, s / 2, s % 2);
  }

  // Jacobian: row 4k + r is x_{k+1,r} - next_r(z_k): the local block, then the identity entry.
  if (objective_ == Objective::ms)
    for (int k = 0; k < segments; ++k)
      for (int r = 0; r < kStates; ++r) {
        for (int i = 0; i < local_; ++i)
          if (const int col = local_index_[static_cast<std::size_t>(k * local_ + i)]; col >= 0)
            jacobian_structure_.push_back({kStates * k + r, col});
        jacobian_structure_.push_back({kStates * k + r, state_index(k + 1, r / 2, r % 2)});
      }

  // Hessian: union of the local blocks (lower triangle), declared once.
  std::map<std::pair<int, int>, int> position;
  auto place = [&](int a, int b) {
    const std::pair<int, int> key(std::max(a, b), std::min(a, b));
    auto [it, inserted] = position.emplace(key, 0);
    return it;
  };
  for (int k = 0; k < segments; ++k)
    for (int i = 0; i < local_; ++i)
      for (int j = 0; j <= i; ++j) {
        const int a = local_index_[static_cast<std::size_t>(k * local_ + i)], b = local_index_[static_cast<std::size_t>(k * local_ + j)];
        if (a >= 0 && b >= 0) place(a, b);
      }
  if (objective_ == Objective::ms)
    for (int axis = 0; axis < 2; ++axis) {
      const int s0 = state_index(stations_ - 1, axis, 0), s1 = state_index(stations_ - 1, axis, 1);
      place(s0, s0), place(s1, s0), place(s1, s1);
    }
  int next_position = 0;
  for (auto& [key, pos] : position) {  // sorted by (row, col): deterministic
    pos = next_position++;
    hessian_structure_.push_back({key.first, key.second});
  }
  auto lookup = [&](int a, int b) { return position.at({std::max(a, b), std::min(a, b)}); };
  hessian_position_.assign(static_cast<std::size_t>(segments * local_ * local_), -1);
  for (int k = 0; k < segments; ++k)
    for (int i = 0; i < local_; ++i)
      for (int j = 0; j < local_; ++j) {
        const int a = local_index_[static_cast<std::size_t>(k * local_ + i)], b = local_index_[static_cast<std::size_t>(k * local_ + j)];
        if (a >= 0 && b >= 0) hessian_position_[static_cast<std::size_t>((k * local_ + i) * local_ + j)] = lookup(a, b);
      }
  if (objective_ == Objective::ms)
    for (int axis = 0; axis < 2; ++axis) {
      const int s0 = state_index(stations_ - 1, axis, 0), s1 = state_index(stations_ - 1, axis, 1);
      tail_hessian_position_[axis][0] = lookup(s0, s0);
      tail_hessian_position_[axis][1] = lookup(s1, s0);
      tail_hessian_position_[axis][2] = lookup(s1, s1);
    }
  x_.assign(static_cast<std::size_t>(num_variables()), 0.0);
}

void PlanningProblem::set_weight(double weight) {
  setup_.weight = weight;
  have_values_ = have_derivatives_ = false;
}

void PlanningProblem::bounds(Eigen::VectorXd& x_lo, Eigen::VectorXd& x_hi, Eigen::VectorXd& g_lo,
                             Eigen::VectorXd& g_hi) const {
  constexpr double kInf = 1e20;
  x_lo = Eigen::VectorXd::Constant(num_variables(), -kInf);
  x_hi = Eigen::VectorXd::Constant(num_variables(), kInf);
  for (int k = 0; k < stations_; ++k) {
    x_lo(y_index(k)) = setup_.y_lo[static_cast<std::size_t>(k)];
    x_hi(y_index(k)) = setup_.y_hi[static_cast<std::size_t>(k)];
    x_lo(v_index(k)) = setup_.v_lo[static_cast<std::size_t>(k)];
    x_hi(v_index(k)) = setup_.v_hi[static_cast<std::size_t>(k)];
  }
  if (objective_ == Objective::ms)
    for (int axis = 0; axis < 2; ++axis)
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector2d& x0 = axis == 0 ? setup_.initial_states.longitudinal : setup_.initial_states.lateral;
        x_lo(state_index(0, axis, c)) = x_hi(state_index(0, axis, c)) = x0(c);
      }
  g_lo = Eigen::VectorXd::Zero(num_constraints());
  g_hi = Eigen::VectorXd::Zero(num_constraints());
}

std::vector<Eigen::Vector2d> PlanningProblem::waypoints(const Eigen::VectorXd& x) const {
  std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(stations_));
  for (int k = 0; k < stations_; ++k)
    points[static_cast<std::size_t>(k)] = setup_.centres[static_cast<std::size_t>(k)] + x(y_index(k)) * setup_.normals[static_cast<std::size_t>(k)];
  return points;
}

std::vector<double> PlanningProblem::speeds(const Eigen::VectorXd& x) const {
  std::vector<double> v(static_cast<std::size_t>(stations_));
  for (int k = 0; k < stations_; ++k) v[static_cast<std::size_t>(k)] = x(v_index(k));
  return v;
}

Eigen::VectorXd PlanningProblem::initial_guess() const {
  // Centre line; speeds from a comfortable profile (2 m/s^2 lateral on the
  // centre-line curvature, 1 m/s^2 longitudinal), clipped to the bounds.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(num_variables());
  const std::size_t n = static_cast<std::size_t>(stations_);
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) {
    x(y_index(int(k))) = std::clamp(0.0, setup_.y_lo[k], setup_.y_hi[k]);
    const double curve_limit = std::sqrt(2.0 / std::max(std::abs(setup_.centre_curvature[k]), 1e-6));
    v[k] = std::clamp(curve_limit, setup_.v_lo[k], setup_.v_hi[k]);
  }
  auto limit = [&](std::size_t from, std::size_t to) {
    const double d = (setup_.centres[to] - setup_.centres[from]).norm();
    v[to] = std::max(setup_.v_lo[to], std::min(v[to], std::sqrt(v[from] * v[from] + 2.0 * 1.0 * d)));
  };
  for (std::size_t k = 0; k + 1 < n; ++k) limit(k, k + 1);
  for (std::size_t k = n - 1; k > 0; --k) limit(k, k - 1);
  for (std::size_t k = 0; k < n; ++k) x(v_index(int(k))) = v[k];
  complete_states(x);
  return x;
}

template <class T>
internal::SegmentKinematics<T> PlanningProblem::kinematics(int k, const T* z) const {
  const std::size_t kk = static_cast<std::size_t>(k);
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
  return internal::segment_kinematics(p_prev, p0, p1, z[3], z[4]);
}

template <class T>
void PlanningProblem::segment(int k, const T* z, T& cost, T next[4]) const {
  const auto s = kinematics(k, z);
  if (objective_ == Objective::ms) {
    lon_filter_.step(z + 5, s.ax, s.dt, next);
    lat_filter_.step(z + 7, s.ay, s.dt, next + 2);
    cost = (next[0] * next[0] + next[2] * next[2]) * s.dt + setup_.weight * s.dt;
  } else {
    cost = (s.ax * s.ax + s.ay * s.ay) * s.dt + setup_.weight * s.dt;
  }
}

void PlanningProblem::complete_states(Eigen::VectorXd& x) const {
  if (objective_ != Objective::ms) return;
  for (int c = 0; c < 2; ++c) {
    x(state_index(0, 0, c)) = setup_.initial_states.longitudinal(c);
    x(state_index(0, 1, c)) = setup_.initial_states.lateral(c);
  }
  double z[9], cost, next[4];
  for (int k = 0; k + 1 < stations_; ++k) {
    for (int i = 0; i < local_; ++i) {
      const int g = local_index_[static_cast<std::size_t>(k * local_ + i)];
      z[i] = g >= 0 ? x(g) : 0.0;
    }
    segment(k, z, cost, next);
    for (int r = 0; r < kStates; ++r) x(state_index(k + 1, r / 2, r % 2)) = next[r];
  }
}

void PlanningProblem::set_point(const double* x) {
  std::copy(x, x + num_variables(), x_.begin());
  have_values_ = have_derivatives_ = false;
}

void PlanningProblem::evaluate_values() {
  if (have_values_) return;
  const int segments = stations_ - 1;
  cost_.assign(static_cast<std::size_t>(segments), 0.0);
  next_.assign(static_cast<std::size_t>(segments * kStates), 0.0);
  double z[9];
  for (int k = 0; k < segments; ++k) {
    for (int i = 0; i < local_; ++i) {
      const int g = local_index_[static_cast<std::size_t>(k * local_ + i)];
      z[i] = g >= 0 ? x_[static_cast<std::size_t>(g)] : 0.0;
    }
    segment(k, z, cost_[static_cast<std::size_t>(k)], &next_[static_cast<std::size_t>(k * kStates)]);
  }
  have_values_ = true;
}

void PlanningProblem::store_derivatives(std::size_t k, int local, const double* cost_g, const double* cost_h,
                                        const double* const* next_g, const double* const* next_h) {
  const std::size_t L = static_cast<std::size_t>(local);
  std::copy(cost_g, cost_g + L, &cost_grad_[k * L]);
  std::copy(cost_h, cost_h + L * L, &cost_hess_[k * L * L]);
  if (objective_ != Objective::ms) return;
  for (std::size_t r = 0; r < kStates; ++r) {
    std::copy(next_g[r], next_g[r] + L, &next_grad_[(k * kStates + r) * L]);
    std::copy(next_h[r], next_h[r] + L * L, &next_hess_[(k * kStates + r) * L * L]);
  }
}

void PlanningProblem::resize_caches() {
  const std::size_t segments = static_cast<std::size_t>(stations_ - 1), L = static_cast<std::size_t>(local_);
  cost_.assign(segments, 0.0);
  next_.assign(segments * kStates, 0.0);
  cost_grad_.assign(segments * L, 0.0);
  cost_hess_.assign(segments * L * L, 0.0);
  next_grad_.assign(objective_ == Objective::ms ? segments * kStates * L : 0, 0.0);
  next_hess_.assign(objective_ == Objective::ms ? segments * kStates * L * L : 0, 0.0);
}

// Generic pass: every local quantity as a Jet over all L local variables (used for MA).
template <int L>
void PlanningProblem::differentiate() {
  using J = internal::Jet<L>;
  resize_caches();
  J z[L], cost, next[4];
  for (int k = 0; k + 1 < stations_; ++k) {
    for (int i = 0; i < L; ++i) {
      const int g = local_index_[static_cast<std::size_t>(k * L + i)];
      z[i] = g >= 0 ? J::variable(x_[static_cast<std::size_t>(g)], i) : J(0.0);
    }
    segment(k, z, cost, next);
    const std::size_t kk = static_cast<std::size_t>(k);
    cost_[kk] = cost.v;
    const double* ng[4] = {next[0].g.data(), next[1].g.data(), next[2].g.data(), next[3].g.data()};
    const double* nh[4] = {next[0].h.data(), next[1].h.data(), next[2].h.data(), next[3].h.data()};
    for (std::size_t r = 0; r < kStates && objective_ == Objective::ms; ++r) next_[kk * kStates + r] = next[r].v;
    store_derivatives(kk, L, cost.g.data(), cost.h.data(), ng, nh);
  }
  have_values_ = have_derivatives_ = true;
}

// MS pass. The kinematics (d, dpsi, a, dt) depend on the 5 variables
// [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}] only, and each filter update
//   next_i = sum_m (M_m(i,:) x + G_m(i) u) e_m - sum_m G_m(i) u,   e_m = exp(l_m dt)
// is linear in that axis's two states x. So the kinematics run as Jet<5>, and
// each next_i is assembled on the 9 local variables by hand: its z-block from a
// Jet<5>, its gradient in x_j from sum_m M_m(i,j) e_m, the z-x cross block from
// that sum's gradient, and a zero x-x block. Five times cheaper than a Jet<9>
// pass; tests/test_problem.cpp checks every entry against finite differences.
void PlanningProblem::differentiate_ms() {
  using J5 = internal::Jet<5>;
  using J9 = internal::Jet<9>;
  resize_caches();
  const BandPassFilter* filters[2] = {&lon_filter_, &lat_filter_};
  auto embed = [](const J5& a) {
    J9 r(a.v);
    r.g.head<5>() = a.g;
    r.h.topLeftCorner<5, 5>() = a.h;
    return r;
  };
  for (int k = 0; k + 1 < stations_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const int* idx = &local_index_[kk * 9];
    double zv[9];
    for (int i = 0; i < 9; ++i) zv[i] = idx[i] >= 0 ? x_[static_cast<std::size_t>(idx[i])] : 0.0;
    J5 z[5];
    for (int i = 0; i < 5; ++i) z[i] = idx[i] >= 0 ? J5::variable(zv[i], i) : J5(0.0);
    const auto s = kinematics(k, z);

    J9 next[4];
    for (int axis = 0; axis < 2; ++axis) {
      const BandPassFilter& f = *filters[axis];
      const J5& u = axis == 0 ? s.ax : s.ay;
      const double x0 = zv[5 + 2 * axis], x1 = zv[6 + 2 * axis];
      const J5 e[2] = {internal::exp(f.eigenvalue(0) * s.dt), internal::exp(f.eigenvalue(1) * s.dt)};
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
    cost_[kk] = cost.v;
    for (std::size_t r = 0; r < kStates; ++r) next_[kk * kStates + r] = next[r].v;
    const double* ng[4] = {next[0].g.data(), next[1].g.data(), next[2].g.data(), next[3].g.data()};
    const double* nh[4] = {next[0].h.data(), next[1].h.data(), next[2].h.data(), next[3].h.data()};
    store_derivatives(kk, 9, cost.g.data(), cost.h.data(), ng, nh);
  }
  have_values_ = have_derivatives_ = true;
}

double PlanningProblem::tail_value() const {
  if (objective_ != Objective::ms) return 0.0;
  double tail = 0.0;
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::Vector2d s(x_[static_cast<std::size_t>(state_index(stations_ - 1, axis, 0))],
                            x_[static_cast<std::size_t>(state_index(stations_ - 1, axis, 1))]);
    tail += s.dot((axis == 0 ? q_lon_ : q_lat_) * s);
  }
  return tail;
}

double PlanningProblem::objective() {
  evaluate_values();
  double f = tail_value();
  for (double c : cost_) f += c;
  return f;
}

void PlanningProblem::constraints(double* g) {
  evaluate_values();
  for (int k = 0; k + 1 < stations_; ++k)
    for (int r = 0; r < kStates && objective_ == Objective::ms; ++r)
      g[kStates * k + r] = x_[static_cast<std::size_t>(state_index(k + 1, r / 2, r % 2))] - next_[static_cast<std::size_t>(kStates * k + r)];
}

void PlanningProblem::gradient(double* grad) {
  if (!have_derivatives_) objective_ == Objective::ms ? differentiate_ms() : differentiate<5>();
  std::fill(grad, grad + num_variables(), 0.0);
  for (int k = 0; k + 1 < stations_; ++k)
    for (int i = 0; i < local_; ++i)
      if (const int g = local_index_[static_cast<std::size_t>(k * local_ + i)]; g >= 0)
        grad[g] += cost_grad_[static_cast<std::size_t>(k * local_ + i)];
  if (objective_ == Objective::ms)
    for (int axis = 0; axis < 2; ++axis) {
      const int i0 = state_index(stations_ - 1, axis, 0), i1 = state_index(stations_ - 1, axis, 1);
      const Eigen::Vector2d s(x_[static_cast<std::size_t>(i0)], x_[static_cast<std::size_t>(i1)]);
      const Eigen::Vector2d d = 2.0 * (axis == 0 ? q_lon_ : q_lat_) * s;
      grad[i0] += d(0);
      grad[i1] += d(1);
    }
}

void PlanningProblem::jacobian(double* values) {
  if (!have_derivatives_) objective_ == Objective::ms ? differentiate_ms() : differentiate<5>();
  std::size_t e = 0;
  for (int k = 0; k + 1 < stations_ && objective_ == Objective::ms; ++k)
    for (int r = 0; r < kStates; ++r) {
      for (int i = 0; i < local_; ++i)
        if (local_index_[static_cast<std::size_t>(k * local_ + i)] >= 0)
          values[e++] = -next_grad_[static_cast<std::size_t>((k * kStates + r) * local_ + i)];
      values[e++] = 1.0;
    }
}

void PlanningProblem::hessian(double sigma, const double* lambda, double* values) {
  if (!have_derivatives_) objective_ == Objective::ms ? differentiate_ms() : differentiate<5>();
  std::fill(values, values + hessian_structure_.size(), 0.0);
  const std::size_t L = static_cast<std::size_t>(local_);
  for (std::size_t k = 0; k + 1 < static_cast<std::size_t>(stations_); ++k)
    for (std::size_t i = 0; i < L; ++i)
      for (std::size_t j = 0; j <= i; ++j) {
        const int pos = hessian_position_[(k * L + i) * L + j];
        if (pos < 0) continue;
        double h = sigma * cost_hess_[(k * L + i) * L + j];
        if (objective_ == Objective::ms)
          for (std::size_t r = 0; r < kStates; ++r)
            h -= lambda[k * kStates + r] * next_hess_[((k * kStates + r) * L + i) * L + j];
        values[pos] += h;
      }
  if (objective_ == Objective::ms)
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Matrix2d& q = axis == 0 ? q_lon_ : q_lat_;
      values[tail_hessian_position_[axis][0]] += 2.0 * sigma * q(0, 0);
      values[tail_hessian_position_[axis][1]] += 2.0 * sigma * q(1, 0);
      values[tail_hessian_position_[axis][2]] += 2.0 * sigma * q(1, 1);
    }
}

}  // namespace calmride::planner
