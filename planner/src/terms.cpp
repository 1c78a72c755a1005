#include "internal/terms.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace calmride::planner::internal {
namespace {

constexpr int K = kKinematicVariables;
using J3 = Jet<3>;  // over [y_{k-1}, y_k, y_{k+1}]
using J5 = Jet<K>;
using Vec5 = Eigen::Matrix<double, K, 1>;
using Mat5 = Eigen::Matrix<double, K, K>;

// |u| as a Jet on the three offsets for a vector u linear in them (d u / d y_i = du[i]):
// d|u| = u.du / |u|, d2|u| = du_i.du_j / |u| - (u.du_i)(u.du_j) / |u|^3.
J3 norm_jet(const Eigen::Vector2d& u, const Eigen::Vector2d (&du)[3]) {
  J3 r(u.norm());
  for (int i = 0; i < 3; ++i) r.g(i) = u.dot(du[i]) / r.v;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.h(i, j) = du[i].dot(du[j]) / r.v - r.g(i) * r.g(j) / r.v;
  return r;
}

// f(psi, L, v0, v1) as a Jet on z5, from f's partials fq and second partials F in
// q = (psi, L, v0, v1), psi and L being Jets on the three offsets.
// d q / d z5 is [grad psi, 0, 0; grad L, 0, 0; e_3; e_4], written out.
// psi null: f does not depend on it (fq(0) and F's first row and column are 0).
J5 lift(const J3* psi, const J3& length, double f, const Eigen::Vector4d& fq, const Eigen::Matrix4d& F) {
  const Eigen::Vector3d& gl = length.g;
  J5 r(f);
  r.g.head<3>() = fq(1) * gl;
  r.g(3) = fq(2), r.g(4) = fq(3);
  r.h.topLeftCorner<3, 3>() = F(1, 1) * gl * gl.transpose() + fq(1) * length.h;
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d col = F(1, 2 + c) * gl;
    r.h.block<3, 1>(0, 3 + c) = col;
    r.h.block<1, 3>(3 + c, 0) = col.transpose();
  }
  if (psi) {
    const Eigen::Vector3d& gp = psi->g;
    const Eigen::Matrix3d cross = gp * gl.transpose();
    r.g.head<3>() += fq(0) * gp;
    r.h.topLeftCorner<3, 3>() += F(0, 0) * gp * gp.transpose() + F(0, 1) * (cross + cross.transpose()) + fq(0) * psi->h;
    for (int c = 0; c < 2; ++c) {
      r.h.block<3, 1>(0, 3 + c) += F(0, 2 + c) * gp;
      r.h.block<1, 3>(3 + c, 0) += F(0, 2 + c) * gp.transpose();
    }
  }
  r.h(3, 3) = F(2, 2), r.h(3, 4) = r.h(4, 3) = F(2, 3), r.h(4, 4) = F(3, 3);
  return r;
}

// Derivatives over p = [ax, ay, dt, states (S)]: a gradient and, for the
// Lagrangian, a Hessian; moved onto z = [z5, states] through the segment's jets.
template <int S>
struct OverP {
  static constexpr int P = 3 + S;
  using Vec = Eigen::Matrix<double, P, 1>;
  using Mat = Eigen::Matrix<double, P, P>;
};

template <int S>
void gradient_on_z(const SegmentJets& j, const typename OverP<S>::Vec& gp, double* out) {
  const Vec5 g5 = gp(0) * j.ax.g + gp(1) * j.ay.g + gp(2) * j.dt.g;
  for (int i = 0; i < K; ++i) out[i] = g5(i);
  for (int s = 0; s < S; ++s) out[K + s] = gp(3 + s);
}

template <int S>
void hessian_on_z(const SegmentJets& j, const typename OverP<S>::Vec& gp, const typename OverP<S>::Mat& hp,
                  double* out) {
  constexpr int L = K + S;
  Eigen::Matrix<double, 3, K> ja;  // rows: d a / d z5
  ja.row(0) = j.ax.g.transpose(), ja.row(1) = j.ay.g.transpose(), ja.row(2) = j.dt.g.transpose();
  const Mat5 h5 =
      gp(0) * j.ax.h + gp(1) * j.ay.h + gp(2) * j.dt.h + ja.transpose() * hp.template topLeftCorner<3, 3>() * ja;
  Eigen::Map<Eigen::Matrix<double, L, L, Eigen::RowMajor>> h(out);
  h.template topLeftCorner<K, K>() = h5;
  if constexpr (S > 0) {
    const Eigen::Matrix<double, K, S> cross = ja.transpose() * hp.template topRightCorner<3, S>();
    h.template topRightCorner<K, S>() = cross;
    h.template bottomLeftCorner<S, K>() = cross.transpose();
    h.template bottomRightCorner<S, S>() = hp.template bottomRightCorner<S, S>();
  }
}

// MA: c_k = (a_x^2 + a_y^2) dt + W dt, no states.
class AccelerationTerms final : public SegmentTerms {
 public:
  using SegmentTerms::SegmentTerms;
  int states() const override { return 0; }
  void initial_states(double*) const override {}
  const std::vector<Eigen::Matrix2d>& terminal_blocks() const override { return no_terminal_; }

  void values(int k, const double* z, double& cost, double*) const override {
    const auto s = kinematics(k, z);
    cost = (s.ax * s.ax + s.ay * s.ay) * s.dt + setup_.weight * s.dt;
  }
  void first_derivatives(const double*, const SegmentJets& j, double& cost, double* cost_gradient, double*,
                         double*) const override {
    OverP<0>::Vec gp;
    cost = value_and_gradient(j, gp);
    gradient_on_z<0>(j, gp, cost_gradient);
  }
  void lagrangian_hessian(const double*, const SegmentJets& j, double sigma, const double*,
                          double* out) const override {
    OverP<0>::Vec gp;
    value_and_gradient(j, gp);
    const double ax = j.ax.v, ay = j.ay.v, dt = j.dt.v;
    OverP<0>::Mat hp;
    hp << 2 * dt, 0, 2 * ax, 0, 2 * dt, 2 * ay, 2 * ax, 2 * ay, 0;
    hessian_on_z<0>(j, sigma * gp, sigma * hp, out);
  }

 private:
  double value_and_gradient(const SegmentJets& j, OverP<0>::Vec& gp) const {
    const double ax = j.ax.v, ay = j.ay.v, dt = j.dt.v;
    gp << 2 * ax * dt, 2 * ay * dt, ax * ax + ay * ay + setup_.weight;
    return (ax * ax + ay * ay) * dt + setup_.weight * dt;
  }
  std::vector<Eigen::Matrix2d> no_terminal_;
};

// MS: the filters are lifted into the problem as states [lon 0, lon 1, lat 0, lat 1];
// c_k = (a_xw^2 + a_yw^2) dt + W dt with the filter outputs after the step.
class FilteredAccelerationTerms final : public SegmentTerms {
  static constexpr int kStates = 4;
  using Vec = OverP<kStates>::Vec;
  using Mat = OverP<kStates>::Mat;
  static constexpr int kDt = 2;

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

  void first_derivatives(const double* z, const SegmentJets& j, double& cost, double* cost_gradient, double* next,
                         double* next_gradient) const override {
    Rows rows;
    filter_rows(z, j, rows);
    for (int r = 0; r < kStates; ++r) {
      next[r] = rows.value[r];
      gradient_on_z<kStates>(j, rows.gradient[r], next_gradient + r * (K + kStates));
    }
    Vec gc;
    cost = cost_value_and_gradient(j, rows, gc);
    gradient_on_z<kStates>(j, gc, cost_gradient);
  }

  // Over p: sigma Hess c - sum_r lambda_r Hess N_r, with
  //   Hess c = sum_axis 2 dt (dN dN^T + N Hess N) + 2 N (dN e_dt^T + e_dt dN^T)   (N: the axis's output row).
  void lagrangian_hessian(const double* z, const SegmentJets& j, double sigma, const double* lambda,
                          double* out) const override {
    Rows rows;
    filter_rows(z, j, rows);
    Vec gc;
    cost_value_and_gradient(j, rows, gc);
    const double dt = j.dt.v;
    Vec gp = sigma * gc;
    Mat hp = Mat::Zero();
    for (int r = 0; r < kStates; ++r) {
      gp -= lambda[r] * rows.gradient[r];
      rows.add_hessian(r, -lambda[r], hp);
    }
    for (int axis = 0; axis < 2; ++axis) {
      const int r = 2 * axis;  // the output component
      const double n = rows.value[r];
      const Vec& dn = rows.gradient[r];
      // dn is non-zero at u, dt and the axis's two states only.
      const int at[4] = {axis, kDt, 3 + 2 * axis, 4 + 2 * axis};
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) hp(at[a], at[b]) += sigma * 2.0 * dt * dn(at[a]) * dn(at[b]);
      rows.add_hessian(r, sigma * 2.0 * dt * n, hp);
      hp.col(kDt) += sigma * 2.0 * n * dn;
      hp.row(kDt) += sigma * 2.0 * n * dn.transpose();
    }
    hessian_on_z<kStates>(j, gp, hp, out);
  }

 private:
  // The four filter rows N_r (r = 2 axis + i) on p, with gradients and (sparse) Hessians:
  //   N_i = sum_m (c_m + G_m(i) u) e_m - u sum_m G_m(i),  c_m = M_m(i, :) x,  e_m = exp(l_m dt),
  // linear in x and u, so only the (u, dt), (dt, dt) and (x_j, dt) second derivatives are non-zero.
  struct Rows {
    double value[kStates];
    Vec gradient[kStates];
    // The non-zero second derivatives: (u, dt), (dt, dt), (x_c, dt) of the row's axis.
    double u_dt[kStates], dt_dt[kStates], x_dt[kStates][2];
    // Adds w Hess N_r to h (p coordinates).
    void add_hessian(int r, double w, Mat& h) const {
      const int axis = r / 2, xi = 3 + 2 * axis;
      h(axis, kDt) += w * u_dt[r], h(kDt, axis) += w * u_dt[r];
      h(kDt, kDt) += w * dt_dt[r];
      for (int c = 0; c < 2; ++c) h(xi + c, kDt) += w * x_dt[r][c], h(kDt, xi + c) += w * x_dt[r][c];
    }
  };
  void filter_rows(const double* z, const SegmentJets& j, Rows& rows) const {
    const double dt = j.dt.v;
    for (int axis = 0; axis < 2; ++axis) {
      const BandPassFilter& f = filters_[axis];
      const double u = axis == 0 ? j.ax.v : j.ay.v;
      const double* x = z + K + 2 * axis;
      const double lm[2] = {f.eigenvalue(0), f.eigenvalue(1)};
      const double e[2] = {std::exp(lm[0] * dt), std::exp(lm[1] * dt)};
      for (int i = 0; i < 2; ++i) {
        const int r = 2 * axis + i, xi = 3 + 2 * axis;
        double value = 0.0, d_u = 0.0, d_dt = 0.0, d_u_dt = 0.0, d_dt_dt = 0.0, d_x[2] = {0, 0}, d_x_dt[2] = {0, 0};
        for (int m = 0; m < 2; ++m) {
          const double g = f.input_mode(m)(i);
          const double a = f.mode(m)(i, 0) * x[0] + f.mode(m)(i, 1) * x[1] + g * u;
          value += a * e[m] - g * u;
          d_u += g * (e[m] - 1.0);
          d_dt += a * lm[m] * e[m];
          d_u_dt += g * lm[m] * e[m];
          d_dt_dt += a * lm[m] * lm[m] * e[m];
          for (int c = 0; c < 2; ++c) {
            d_x[c] += f.mode(m)(i, c) * e[m];
            d_x_dt[c] += f.mode(m)(i, c) * lm[m] * e[m];
          }
        }
        rows.value[r] = value;
        Vec& g = rows.gradient[r];
        g.setZero();
        g(axis) = d_u, g(kDt) = d_dt, g(xi) = d_x[0], g(xi + 1) = d_x[1];
        rows.u_dt[r] = d_u_dt, rows.dt_dt[r] = d_dt_dt, rows.x_dt[r][0] = d_x_dt[0], rows.x_dt[r][1] = d_x_dt[1];
      }
    }
  }
  double cost_value_and_gradient(const SegmentJets& j, const Rows& rows, Vec& gc) const {
    const double dt = j.dt.v, n0 = rows.value[0], n2 = rows.value[2];
    gc = 2.0 * dt * (n0 * rows.gradient[0] + n2 * rows.gradient[2]);
    gc(kDt) += n0 * n0 + n2 * n2 + setup_.weight;
    return (n0 * n0 + n2 * n2) * dt + setup_.weight * dt;
  }

  BandPassFilter filters_[2];
  std::vector<Eigen::Matrix2d> terminal_;
};

}  // namespace

SegmentKinematics<double> SegmentTerms::kinematics(int k, const double* z) const {
  const auto kk = static_cast<std::size_t>(k);
  auto point = [&](std::size_t station, double y, double out[2]) {
    out[0] = setup_.centres[station].x() + y * setup_.normals[station].x();
    out[1] = setup_.centres[station].y() + y * setup_.normals[station].y();
  };
  double p_prev[2], p0[2], p1[2];
  if (k == 0) {
    p_prev[0] = setup_.previous_point.x(), p_prev[1] = setup_.previous_point.y();
  } else {
    point(kk - 1, z[0], p_prev);
  }
  point(kk, z[1], p0);
  point(kk + 1, z[2], p1);
  return segment_kinematics_in(setup_.kinematics, p_prev, p0, p1, z[3], z[4]);
}

// Two layers: the heading change psi and the length L as Jets on the three offsets,
// then a_x, a_y, dt as closed-form functions of q = (psi, L, v0, v1):
//   a_x = (v1^2 - v0^2) / (2 L),  a_y = s^2 psi / L with s = (v0 + v1) / 2,  dt = 2 L / (v0 + v1)
// (the same as segment_kinematics; tests/test_problem.cpp checks all against finite differences).
SegmentJets SegmentTerms::jets(int k, const double* z) const {
  // hp = p_k - p_{k-1} and h = p_{k+1} - p_k are linear in the offsets y = (y_{k-1}, y_k, y_{k+1}):
  // d hp / d y = (-n_{k-1}, n_k, 0) and d h / d y = (0, -n_k, n_{k+1}) (y_{k-1} is fixed at k = 0).
  const auto kk = static_cast<std::size_t>(k);
  const Eigen::Vector2d prev =
      k == 0 ? setup_.previous_point : Eigen::Vector2d(setup_.centres[kk - 1] + z[0] * setup_.normals[kk - 1]);
  const Eigen::Vector2d p0 = setup_.centres[kk] + z[1] * setup_.normals[kk],
                        p1 = setup_.centres[kk + 1] + z[2] * setup_.normals[kk + 1];
  const Eigen::Vector2d hp = p0 - prev, h = p1 - p0;
  const Eigen::Vector2d zero = Eigen::Vector2d::Zero();
  const Eigen::Vector2d dhp[3] = {k == 0 ? zero : Eigen::Vector2d(-setup_.normals[kk - 1]), setup_.normals[kk], zero};
  const Eigen::Vector2d dh[3] = {zero, -setup_.normals[kk], setup_.normals[kk + 1]};
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };

  const J3 length = norm_jet(h, dh);
  // psi = atan2(C, D), C = hp x h, D = hp . h (both bilinear in hp and h): the paper's
  // a_y only (a_x and dt do not depend on it; continuous kinematics leaves it 0).
  J3 psi(0.0);
  if (setup_.kinematics == KinematicsModel::paper) {
    J3 C(cross(hp, h)), D(hp.dot(h));
    for (int i = 0; i < 3; ++i) {
      C.g(i) = cross(dhp[i], h) + cross(hp, dh[i]);
      D.g(i) = dhp[i].dot(h) + hp.dot(dh[i]);
      for (int j = 0; j < 3; ++j) {
        C.h(i, j) = cross(dhp[i], dh[j]) + cross(dhp[j], dh[i]);
        D.h(i, j) = dhp[i].dot(dh[j]) + dhp[j].dot(dh[i]);
      }
    }
    psi = atan2(C, D);
  }

  const double p = psi.v, L = length.v, v0 = z[3], v1 = z[4], s = 0.5 * (v0 + v1), S = v0 + v1;
  SegmentJets j;
  {  // a_x
    const double d = v1 * v1 - v0 * v0;
    Eigen::Matrix4d F = Eigen::Matrix4d::Zero();
    F(1, 1) = d / (L * L * L);
    F(1, 2) = F(2, 1) = v0 / (L * L);
    F(1, 3) = F(3, 1) = -v1 / (L * L);
    F(2, 2) = -1.0 / L;
    F(3, 3) = 1.0 / L;
    j.ax = lift(nullptr, length, d / (2.0 * L), Eigen::Vector4d(0.0, -d / (2.0 * L * L), -v0 / L, v1 / L), F);
  }
  if (setup_.kinematics == KinematicsModel::continuous) {  // a_y = v0^2 kappa, kappa the station curvature
    // The three waypoints as Jets on the offsets (p = c + y n; the first fixed at k = 0).
    const Eigen::Vector2d points[3] = {prev, p0, p1};
    J3 wp[3][2];
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 2; ++c) {
        wp[i][c] = J3(points[i](c));
        if (i > 0 || k > 0) wp[i][c].g(i) = setup_.normals[kk + static_cast<std::size_t>(i) - 1](c);
      }
    const J3 kappa = station_curvature(wp[0], wp[1], wp[2]);
    Eigen::Matrix4d F = Eigen::Matrix4d::Zero();  // in q = (kappa, L, v0, v1)
    F(0, 2) = F(2, 0) = 2.0 * v0;
    F(2, 2) = 2.0 * kappa.v;
    j.ay = lift(&kappa, length, v0 * v0 * kappa.v, Eigen::Vector4d(v0 * v0, 0.0, 2.0 * v0 * kappa.v, 0.0), F);
  } else {  // a_y
    Eigen::Matrix4d F;
    const double vv = p / (2.0 * L), pl = -s * s / (L * L), pv = s / L, ll = 2.0 * s * s * p / (L * L * L),
                 lv = -s * p / (L * L);
    F << 0, pl, pv, pv,  //
        pl, ll, lv, lv,  //
        pv, lv, vv, vv,  //
        pv, lv, vv, vv;
    j.ay = lift(&psi, length, s * s * p / L, Eigen::Vector4d(s * s / L, -s * s * p / (L * L), s * p / L, s * p / L), F);
  }
  {  // dt
    Eigen::Matrix4d F;
    const double lv = -2.0 / (S * S), vv = 4.0 * L / (S * S * S);
    F << 0, 0, 0, 0,    //
        0, 0, lv, lv,   //
        0, lv, vv, vv,  //
        0, lv, vv, vv;
    j.dt = lift(nullptr, length, 2.0 * L / S, Eigen::Vector4d(0.0, 2.0 / S, -2.0 * L / (S * S), -2.0 * L / (S * S)), F);
  }
  return j;
}

std::unique_ptr<SegmentTerms> make_terms(const ProblemSetup& setup) {
  if (setup.objective == Objective::ms) return std::make_unique<FilteredAccelerationTerms>(setup);
  return std::make_unique<AccelerationTerms>(setup);
}

}  // namespace calmride::planner::internal
