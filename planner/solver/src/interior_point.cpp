#include "calmride/planner/interior_point.hpp"

#include "calmride/planner/banded_ldlt.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <utility>

namespace calmride::planner {
namespace {

// Element i of a std::vector by the signed indices the solver counts in (int, Eigen::Index).
template <class Vector, class Index>
auto& at(Vector& v, Index i) {
  return v[static_cast<std::size_t>(i)];
}

constexpr double kInfinity = 1e19;  // |bound| at or above this is no bound (Ipopt's nlp_lower/upper_bound_inf)
constexpr double kEps = std::numeric_limits<double>::epsilon();

// Algorithm constants; names and values follow Waechter & Biegler (2006) where they have one.
constexpr double kKappaEpsilon = 10.0;            // barrier problem solved when E_mu <= kappa_eps mu
constexpr double kKappaMu = 0.2, kThetaMu = 1.5;  // mu <- min(kappa_mu mu, mu^theta_mu)
constexpr double kTauMin = 0.99;                  // fraction to the boundary
constexpr double kKappaSigma = 1e10;              // bound multipliers kept within [mu/(k s), k mu/s]
constexpr double kScaleMax = 100.0;               // s_max of the scaled optimality error
constexpr double kMaxGradient = 100.0;            // gradient-based scaling (Ipopt's nlp_scaling_max_gradient)
constexpr double kArmijo = 1e-8;                  // sufficient decrease of the merit function
constexpr double kMinStep = 1e-14;                // shorter steps end the line search
constexpr double kRho = 0.1;                      // penalty: predicted decrease >= rho nu |c|_1
// Further limits of a converged point (Ipopt's dual_inf_tol, constr_viol_tol, compl_inf_tol),
// here on the scaled problem.
constexpr double kDualInfeasibility = 1.0, kConstraintViolation = 1e-4, kComplementarity = 1e-4;
// Acceptable: an error this small for kAcceptableIterations iterations in a row, or when
// the line search stalls (rounding), ends the solve "acceptable" (Ipopt's acceptable_tol,
// acceptable_iter, acceptable_constr_viol_tol): where the Hessian is large (a strong jerk
// term) the dual residual has a rounding floor, about eps |H| |x|, above a tight tolerance.
constexpr double kAcceptableTolerance = 1e-6, kAcceptableViolation = 1e-2;
constexpr int kAcceptableIterations = 15;
constexpr int kFloorIterations = 2;  // iterations without progress at the smallest barrier (at_rounding_floor)
// Start point: cold starts as Ipopt's defaults; warm starts begin near a solution.
constexpr double kColdMu = 0.1, kColdPush = 1e-2;
constexpr double kWarmMu = 1e-4, kWarmDualMu = 1e-7, kWarmPush = 1e-6;
// Inertia correction (Ipopt's perturbation scheme).
constexpr double kFirstDelta = 1e-4, kMinDelta = 1e-20, kMaxDelta = 1e40;
constexpr double kDeltaConstraints = 1e-8;  // times mu^(1/4), when the Jacobian looks rank deficient

double inf_norm(const std::vector<double>& v) {
  double r = 0.0;
  for (double a : v) r = std::max(r, std::abs(a));
  return r;
}
double one_norm(const std::vector<double>& v) {
  double r = 0.0;
  for (double a : v) r += std::abs(a);
  return r;
}

}  // namespace

namespace internal {
// Everything that depends only on the problem's shape, plus the per-iterate storage.
struct InteriorPointWorkspace {
  // Shape key: sizes, patterns, and which variables are fixed, which bounds finite, which rows equalities.
  int n = 0, m = 0;
  std::vector<MatrixEntry> jacobian, hessian;
  std::vector<char> kind;  // per variable: bit 0 fixed, bit 1 lower, bit 2 upper; per row: bit 3 equality

  // Primal unknowns p = [free variables, slacks of inequality rows].
  int np = 0;
  std::vector<int> primal_of_variable;  // -1 if fixed
  std::vector<int> variable_of_primal;  // -1 for a slack
  std::vector<int> slack_of_row;        // -1 for an equality row
  // KKT unknown order (primal and rows interleaved stage by stage) and band positions.
  BandedLdlt kkt;
  std::vector<int> position_of_primal, position_of_row;
  std::vector<int> jacobian_band, hessian_band;  // entry -> (row, col) in the band, -1 if a fixed variable
  std::vector<int> primal_diagonal, row_diagonal, slack_band;

  // Iterate storage.
  std::vector<double> x, x_lo, x_hi, g_lo, g_hi;  // size n / m; g_lo, g_hi scaled by row_scale
  std::vector<double> row_scale,
      lambda_unscaled;  // per row: the gradient-based scale; lambda s_r (the NLP's Hessian weights)
  std::vector<double> p, lo, hi, zl, zu, dp, dzl, dzu, p_trial;
  std::vector<char> has_lo, has_hi;
  std::vector<double> grad, grad_p, jac_values, hess_values;
  std::vector<double> g, c, c_trial, lambda, dlambda, residual_d, jt_lambda;
  std::vector<double> rhs, solution, jd;

  bool matches(const Nlp& nlp, const std::vector<char>& k) const {
    return nlp.num_variables() == n && nlp.num_constraints() == m && k == kind &&
           std::equal(jacobian.begin(), jacobian.end(), nlp.jacobian_structure().begin(),
                      nlp.jacobian_structure().end(), same) &&
           std::equal(hessian.begin(), hessian.end(), nlp.hessian_structure().begin(), nlp.hessian_structure().end(),
                      same);
  }
  static bool same(const MatrixEntry& a, const MatrixEntry& b) { return a.row == b.row && a.col == b.col; }

  void build(const Nlp& nlp, std::vector<char> k);
  // build's steps.
  void number_unknowns();
  int order_kkt(const Nlp& nlp);
  void pair_defining_rows(const std::vector<int>& defines);
  void place_in_band();
  void size_buffers();
  int bandwidth_for(const std::vector<double>& variable_keys, const std::vector<double>& row_keys,
                    std::vector<int>& primal_pos, std::vector<int>& row_pos) const;
};
}  // namespace internal
using internal::InteriorPointWorkspace;

namespace {
constexpr char kFixed = 1, kLower = 2, kUpper = 4, kEquality = 8;

std::vector<char> shape_kind(const Eigen::VectorXd& xl, const Eigen::VectorXd& xu, const Eigen::VectorXd& gl,
                             const Eigen::VectorXd& gu) {
  std::vector<char> kind(static_cast<std::size_t>(xl.size() + gl.size()), 0);
  for (Eigen::Index i = 0; i < xl.size(); ++i) {
    char k = 0;
    if (xl(i) == xu(i)) k |= kFixed;
    if (xl(i) > -kInfinity) k |= kLower;
    if (xu(i) < kInfinity) k |= kUpper;
    at(kind, i) = k;
  }
  for (Eigen::Index r = 0; r < gl.size(); ++r) at(kind, xl.size() + r) = gl(r) == gu(r) ? kEquality : 0;
  return kind;
}
}  // namespace

// Orders the free variables by `variable_keys[j]` (j: primal index) and puts each row
// (and its slack just before it) at `row_keys[r]` among them; returns the KKT matrix's half-bandwidth.
int InteriorPointWorkspace::bandwidth_for(const std::vector<double>& variable_keys, const std::vector<double>& row_keys,
                                          std::vector<int>& primal_pos, std::vector<int>& row_pos) const {
  struct Item {
    double key;
    int order, id;  // id >= 0: primal; id < 0: row -1 - id
  };
  std::vector<Item> items;
  items.reserve(static_cast<std::size_t>(np + m));
  for (int j = 0; j < np; ++j)
    if (at(variable_of_primal, j) >= 0) items.push_back({at(variable_keys, j), 0, j});
  // A row pivoted before all of its variables would have a zero pivot: put such a
  // row just after its earliest free variable.
  std::vector<double> earliest(static_cast<std::size_t>(m), std::numeric_limits<double>::infinity());
  for (const MatrixEntry& e : jacobian)
    if (const int j = at(primal_of_variable, e.col); j >= 0)
      at(earliest, e.row) = std::min(at(earliest, e.row), at(variable_keys, j));
  for (int r = 0; r < m; ++r) {
    double key = at(row_keys, r);
    if (std::isfinite(at(earliest, r)) && key <= at(earliest, r))
      key = std::nextafter(at(earliest, r), std::numeric_limits<double>::infinity());
    if (const int s = at(slack_of_row, r); s >= 0) items.push_back({key, 1, s});
    items.push_back({key, 2, -1 - r});
  }
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& a, const Item& b) { return a.key != b.key ? a.key < b.key : a.order < b.order; });
  primal_pos.assign(static_cast<std::size_t>(np), 0);
  row_pos.assign(static_cast<std::size_t>(m), 0);
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].id >= 0)
      at(primal_pos, items[i].id) = static_cast<int>(i);
    else
      at(row_pos, -1 - items[i].id) = static_cast<int>(i);
  }
  int b = 0;
  for (const MatrixEntry& e : jacobian)
    if (const int j = at(primal_of_variable, e.col); j >= 0)
      b = std::max(b, std::abs(at(row_pos, e.row) - at(primal_pos, j)));
  for (const MatrixEntry& e : hessian) {
    const int i = at(primal_of_variable, e.row), j = at(primal_of_variable, e.col);
    if (i >= 0 && j >= 0) b = std::max(b, std::abs(at(primal_pos, i) - at(primal_pos, j)));
  }
  for (int r = 0; r < m; ++r)
    if (const int s = at(slack_of_row, r); s >= 0) b = std::max(b, std::abs(at(row_pos, r) - at(primal_pos, s)));
  return b;
}

void InteriorPointWorkspace::build(const Nlp& nlp, std::vector<char> k) {
  n = nlp.num_variables();
  m = nlp.num_constraints();
  jacobian = nlp.jacobian_structure();
  hessian = nlp.hessian_structure();
  kind = std::move(k);
  number_unknowns();
  kkt.resize(np + m, order_kkt(nlp));
  pair_defining_rows(nlp.defined_variables());
  place_in_band();
  size_buffers();
}

// The primal unknowns: the free variables, then a slack per inequality row.
void InteriorPointWorkspace::number_unknowns() {
  const auto N = static_cast<std::size_t>(n), M = static_cast<std::size_t>(m);
  primal_of_variable.assign(N, -1);
  variable_of_primal.clear();
  for (int i = 0; i < n; ++i)
    if (!(at(kind, i) & kFixed)) {
      at(primal_of_variable, i) = static_cast<int>(variable_of_primal.size());
      variable_of_primal.push_back(i);
    }
  slack_of_row.assign(M, -1);
  for (int r = 0; r < m; ++r)
    if (!(kind[N + static_cast<std::size_t>(r)] & kEquality)) {
      at(slack_of_row, r) = static_cast<int>(variable_of_primal.size());
      variable_of_primal.push_back(-1);
    }
  np = static_cast<int>(variable_of_primal.size());
}

// The KKT order (position_of_primal, position_of_row) with the narrowest band; returns its half-bandwidth.
int InteriorPointWorkspace::order_kkt(const Nlp& nlp) {
  const auto N = static_cast<std::size_t>(n), M = static_cast<std::size_t>(m);
  // Candidate orders: variables by index with each row after its last free
  // variable or at the middle of them (the narrower band of the two); and, where
  // the NLP gives stages, stage by stage, each stage's variables in reverse index
  // order, a row that defines a variable right after it (a 2x2 pivot), other rows
  // first in the stage of their last variable. The staged order is taken when
  // there is one: its 2x2 pivots [h 1; 1 0] never vanish, where a 1x1 row pivot can.
  std::vector<double> first(M, -1.0), last(M, -1.0), last_stage(M, -1.0);
  const std::vector<int> stages = nlp.variable_stages();
  const bool staged = stages.size() == N;
  for (const MatrixEntry& e : jacobian)
    if (const int j = at(primal_of_variable, e.col); j >= 0) {
      auto& f = at(first, e.row);
      f = f < 0.0 ? j : std::min(f, static_cast<double>(j));
      at(last, e.row) = std::max(at(last, e.row), static_cast<double>(j));
      if (staged) at(last_stage, e.row) = std::max(at(last_stage, e.row), static_cast<double>(at(stages, e.col)));
    }
  std::vector<double> by_index(static_cast<std::size_t>(np)), by_stage(static_cast<std::size_t>(np));
  for (int j = 0; j < np; ++j) {
    at(by_index, j) = j;
    const int i = at(variable_of_primal, j);
    if (staged && i >= 0) at(by_stage, j) = at(stages, i) + 0.9 - 0.5 * j / (np + 1.0);
  }
  const std::vector<int> defines = nlp.defined_variables();
  std::vector<double> after(M), middle(M), stage_first(M);
  for (std::size_t r = 0; r < M; ++r) {
    after[r] = last[r] + 0.5;
    middle[r] = std::floor(0.5 * (first[r] + last[r])) + 0.5;
    stage_first[r] = last_stage[r] + 0.1;
    if (staged && defines.size() == M && defines[r] >= 0)
      if (const int j = at(primal_of_variable, defines[r]); j >= 0)
        stage_first[r] = std::nextafter(at(by_stage, j), std::numeric_limits<double>::infinity());
  }
  int best = -1;
  std::vector<int> pp, rp;
  auto consider = [&](const std::vector<double>& vk, const std::vector<double>& rk) {
    const int b = bandwidth_for(vk, rk, pp, rp);
    if (best < 0 || b < best) best = b, position_of_primal = pp, position_of_row = rp;
  };
  if (staged) {
    consider(by_stage, stage_first);
  } else {
    consider(by_index, after);
    consider(by_index, middle);
  }
  return best;
}

// 2x2 pivots: a row that defines a variable, right after it.
void InteriorPointWorkspace::pair_defining_rows(const std::vector<int>& defines) {
  std::vector<char> pairs(static_cast<std::size_t>(np + m), 0);
  bool paired = false;
  if (defines.size() == static_cast<std::size_t>(m))
    for (int r = 0; r < m; ++r)
      if (const int i = at(defines, r); i >= 0)
        if (const int j = at(primal_of_variable, i); j >= 0) {
          const int pv = at(position_of_primal, j);
          if (at(position_of_row, r) == pv + 1 && !at(pairs, pv) && (pv == 0 || !at(pairs, pv - 1)))
            at(pairs, pv) = 1, paired = true;
        }
  if (paired) kkt.set_pairs(pairs);
}

// Each Jacobian, Hessian, diagonal and slack entry's place in the band storage.
void InteriorPointWorkspace::place_in_band() {
  const auto M = static_cast<std::size_t>(m);
  const int stride = kkt.storage_rows();
  auto band = [stride](int i, int j) { return i >= j ? (i - j) + j * stride : (j - i) + i * stride; };
  jacobian_band.assign(jacobian.size(), -1);
  for (std::size_t e = 0; e < jacobian.size(); ++e)
    if (const int j = at(primal_of_variable, jacobian[e].col); j >= 0)
      jacobian_band[e] = band(at(position_of_row, jacobian[e].row), at(position_of_primal, j));
  hessian_band.assign(hessian.size(), -1);
  for (std::size_t e = 0; e < hessian.size(); ++e) {
    const int i = at(primal_of_variable, hessian[e].row), j = at(primal_of_variable, hessian[e].col);
    if (i >= 0 && j >= 0) hessian_band[e] = band(at(position_of_primal, i), at(position_of_primal, j));
  }
  primal_diagonal.resize(static_cast<std::size_t>(np));
  for (int j = 0; j < np; ++j) at(primal_diagonal, j) = band(at(position_of_primal, j), at(position_of_primal, j));
  row_diagonal.resize(M);
  slack_band.assign(M, -1);
  for (int r = 0; r < m; ++r) {
    at(row_diagonal, r) = band(at(position_of_row, r), at(position_of_row, r));
    if (const int s = at(slack_of_row, r); s >= 0)
      at(slack_band, r) = band(at(position_of_row, r), at(position_of_primal, s));
  }
}

void InteriorPointWorkspace::size_buffers() {
  const auto N = static_cast<std::size_t>(n), M = static_cast<std::size_t>(m);
  const auto P = static_cast<std::size_t>(np), K = static_cast<std::size_t>(np + m);
  x.assign(N, 0.0), x_lo.assign(N, 0.0), x_hi.assign(N, 0.0), g_lo.assign(M, 0.0), g_hi.assign(M, 0.0);
  for (auto* v : {&p, &lo, &hi, &zl, &zu, &dp, &dzl, &dzu, &p_trial, &grad_p, &residual_d, &jt_lambda})
    v->assign(P, 0.0);
  has_lo.assign(P, 0), has_hi.assign(P, 0);
  grad.assign(N, 0.0);
  jac_values.assign(jacobian.size(), 0.0);
  hess_values.assign(hessian.size(), 0.0);
  for (auto* v : {&g, &c, &c_trial, &lambda, &dlambda, &jd, &row_scale, &lambda_unscaled}) v->assign(M, 0.0);
  for (auto* v : {&rhs, &solution}) v->assign(K, 0.0);
}

InteriorPointSolver::InteriorPointSolver() = default;
InteriorPointSolver::~InteriorPointSolver() = default;

namespace {

// One solve on a prepared workspace.
class Run {
 public:
  using Workspace = InteriorPointWorkspace;
  Run(Workspace& w, Nlp& nlp, const SolverOptions& options) : w_(w), nlp_(nlp), options_(options) {}

  SolveResult solve(const Eigen::VectorXd& x0, const Duals* duals);

 private:
  struct Stop {
    SolveStatus status;
    const char* name;  // Ipopt's status name
    const char* message;
  };
  struct Merit {
    double value = 0.0, slope = 0.0;  // phi_mu + nu |c|_1 and its slope along dp
    double c1 = 0.0;                  // |c|_1
    bool tiny = false;                // the step is below rounding: taken whole
  };

  // Primal unknowns to the NLP's variables (fixed ones stay at their value).
  void scatter(const std::vector<double>& p) {
    for (int j = 0; j < w_.np; ++j)
      if (const int i = at(w_.variable_of_primal, j); i >= 0) at(w_.x, i) = at(p, j);
  }
  // f and c at p (the NLP's current point becomes p).
  bool evaluate_values(const std::vector<double>& p, double& f, std::vector<double>& c) {
    scatter(p);
    nlp_.set_point(w_.x.data());
    f = objective_scale_ * nlp_.objective();
    nlp_.constraints(w_.g.data());
    bool finite = std::isfinite(f);
    for (int r = 0; r < w_.m; ++r) {
      const auto rr = static_cast<std::size_t>(r);
      w_.g[rr] *= w_.row_scale[rr];
      const int s = w_.slack_of_row[rr];
      c[rr] = w_.g[rr] - (s >= 0 ? at(p, s) : w_.g_lo[rr]);
      finite = finite && std::isfinite(c[rr]);
    }
    return finite;
  }
  // Gradient and Jacobian at the NLP's current point.
  void evaluate_first_derivatives() {
    nlp_.gradient(w_.grad.data());
    nlp_.jacobian(w_.jac_values.data());
    for (int j = 0; j < w_.np; ++j) {
      const int i = at(w_.variable_of_primal, j);
      at(w_.grad_p, j) = i >= 0 ? objective_scale_ * at(w_.grad, i) : 0.0;
    }
    for (std::size_t e = 0; e < w_.jacobian.size(); ++e) w_.jac_values[e] *= at(w_.row_scale, w_.jacobian[e].row);
  }
  // Ipopt's gradient-based scaling at the start point: f and each row scaled down so that
  // no gradient entry exceeds 100 (nlp_scaling_max_gradient), never below 1e-8; the
  // tolerances then apply to the scaled problem, as Ipopt's do.
  void choose_scaling() {
    nlp_.gradient(w_.grad.data());
    nlp_.jacobian(w_.jac_values.data());
    double gmax = 0.0;
    for (int j = 0; j < w_.np; ++j)
      if (const int i = at(w_.variable_of_primal, j); i >= 0) gmax = std::max(gmax, std::abs(at(w_.grad, i)));
    objective_scale_ = std::max(1e-8, std::min(1.0, kMaxGradient / std::max(gmax, 1e-300)));
    std::fill(w_.row_scale.begin(), w_.row_scale.end(), 0.0);
    for (std::size_t e = 0; e < w_.jacobian.size(); ++e)
      if (at(w_.primal_of_variable, w_.jacobian[e].col) >= 0) {
        double& r = at(w_.row_scale, w_.jacobian[e].row);
        r = std::max(r, std::abs(w_.jac_values[e]));
      }
    for (double& r : w_.row_scale) r = std::max(1e-8, std::min(1.0, kMaxGradient / std::max(r, 1e-300)));
  }
  void transpose_times(const std::vector<double>& y, std::vector<double>& out) const {  // out = J^T y
    std::fill(out.begin(), out.end(), 0.0);
    for (std::size_t e = 0; e < w_.jacobian.size(); ++e)
      if (const int j = at(w_.primal_of_variable, w_.jacobian[e].col); j >= 0)
        at(out, j) += w_.jac_values[e] * at(y, w_.jacobian[e].row);
    for (int r = 0; r < w_.m; ++r)
      if (const int s = at(w_.slack_of_row, r); s >= 0) at(out, s) -= at(y, r);
  }
  void times(const std::vector<double>& d, std::vector<double>& out) const {  // out = J d
    std::fill(out.begin(), out.end(), 0.0);
    for (std::size_t e = 0; e < w_.jacobian.size(); ++e)
      if (const int j = at(w_.primal_of_variable, w_.jacobian[e].col); j >= 0)
        at(out, w_.jacobian[e].row) += w_.jac_values[e] * at(d, j);
    for (int r = 0; r < w_.m; ++r)
      if (const int s = at(w_.slack_of_row, r); s >= 0) at(out, r) -= at(d, s);
  }
  double barrier(const std::vector<double>& p, double f) const {
    double phi = f;
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      if (w_.has_lo[jj]) phi -= mu_ * std::log(p[jj] - w_.lo[jj]);
      if (w_.has_hi[jj]) phi -= mu_ * std::log(w_.hi[jj] - p[jj]);
    }
    return phi;
  }
  // J^T lambda and the dual residual grad f + J^T lambda - z_L + z_U at the current iterate.
  void update_dual_residual() {
    transpose_times(w_.lambda, w_.jt_lambda);
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      w_.residual_d[jj] = w_.grad_p[jj] + w_.jt_lambda[jj] - w_.zl[jj] + w_.zu[jj];
    }
  }
  // The optimality error at barrier mu (after update_dual_residual).
  struct Errors {
    double dual = 0.0, primal = 0.0, complementarity = 0.0, scaled = 0.0;
  };
  Errors errors(double mu) const {
    double sum_z = 0.0, complementarity = 0.0;
    int bounds = 0;
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      if (w_.has_lo[jj])
        ++bounds, sum_z += w_.zl[jj],
            complementarity = std::max(complementarity, std::abs(w_.zl[jj] * (w_.p[jj] - w_.lo[jj]) - mu));
      if (w_.has_hi[jj])
        ++bounds, sum_z += w_.zu[jj],
            complementarity = std::max(complementarity, std::abs(w_.zu[jj] * (w_.hi[jj] - w_.p[jj]) - mu));
    }
    Errors e;
    e.dual = inf_norm(w_.residual_d);
    e.primal = inf_norm(w_.c);
    e.complementarity = complementarity;
    const double s_d = std::max(kScaleMax, (one_norm(w_.lambda) + sum_z) / std::max(1, w_.m + bounds)) / kScaleMax;
    const double s_c = std::max(kScaleMax, sum_z / std::max(1, bounds)) / kScaleMax;
    e.scaled = std::max({e.dual / s_d, e.primal, complementarity / s_c});
    return e;
  }
  // Writes the KKT matrix [H + Sigma + dw I, J^T; J, -dc I] into the band.
  void assemble(double delta_w, double delta_c) {
    BandedLdlt& k = w_.kkt;
    k.set_zero();
    double* band = &k.at(0, 0);
    for (std::size_t e = 0; e < w_.hessian.size(); ++e)
      if (w_.hessian_band[e] >= 0) band[w_.hessian_band[e]] += w_.hess_values[e];
    for (std::size_t e = 0; e < w_.jacobian.size(); ++e)
      if (w_.jacobian_band[e] >= 0) band[w_.jacobian_band[e]] += w_.jac_values[e];
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      double sigma = delta_w;
      if (w_.has_lo[jj]) sigma += w_.zl[jj] / (w_.p[jj] - w_.lo[jj]);
      if (w_.has_hi[jj]) sigma += w_.zu[jj] / (w_.hi[jj] - w_.p[jj]);
      band[w_.primal_diagonal[jj]] += sigma;
    }
    for (int r = 0; r < w_.m; ++r) {
      const auto rr = static_cast<std::size_t>(r);
      band[w_.row_diagonal[rr]] = -delta_c;
      if (w_.slack_band[rr] >= 0) band[w_.slack_band[rr]] = -1.0;
    }
  }
  // Factors with the smallest perturbation that gives the inertia (np, m, 0).
  bool factor_with_inertia_correction() {
    double delta_w = 0.0, delta_c = 0.0;
    for (int attempt = 0; attempt < 200; ++attempt) {
      assemble(delta_w, delta_c);
      const Inertia in = w_.kkt.factor();
      if (in.zero == 0 && in.positive == w_.np && in.negative == w_.m) {
        if (delta_w > 0.0) last_delta_w_ = delta_w;
        delta_w_ = delta_w, delta_c_ = delta_c;
        return true;
      }
      if (in.zero > 0 && delta_c == 0.0 && w_.m > 0) {
        delta_c = kDeltaConstraints * std::pow(mu_, 0.25);
        continue;
      }
      if (delta_w == 0.0)
        delta_w = last_delta_w_ == 0.0 ? kFirstDelta : std::max(kMinDelta, last_delta_w_ / 3.0);
      else
        delta_w *= last_delta_w_ == 0.0 ? 100.0 : 8.0;
      if (delta_w > kMaxDelta) return false;
    }
    return false;
  }
  // Solves the factored KKT system for `rhs` into `solution`.
  // Solves the factored KKT system for `rhs` into `solution`. (Iterative refinement,
  // tried, changed no solve: where the iterates stall, the floor is rounding in the residual.)
  void solve_kkt() {
    std::copy(w_.rhs.begin(), w_.rhs.end(), w_.solution.begin());
    w_.kkt.solve(w_.solution.data());
  }
  // rhs = -[grad phi_mu + J^T lambda; c]; `c` may be a second-order-corrected residual.
  void set_rhs(const std::vector<double>& c) {
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      double r = w_.grad_p[jj] + w_.jt_lambda[jj];
      if (w_.has_lo[jj]) r -= mu_ / (w_.p[jj] - w_.lo[jj]);
      if (w_.has_hi[jj]) r += mu_ / (w_.hi[jj] - w_.p[jj]);
      at(w_.rhs, w_.position_of_primal[jj]) = -r;
    }
    for (int r = 0; r < w_.m; ++r) at(w_.rhs, w_.position_of_row[static_cast<std::size_t>(r)]) = -at(c, r);
  }
  void read_solution(std::vector<double>& dp, std::vector<double>* dl) const {
    for (int j = 0; j < w_.np; ++j) at(dp, j) = at(w_.solution, w_.position_of_primal[static_cast<std::size_t>(j)]);
    if (dl)
      for (int r = 0; r < w_.m; ++r)
        (*dl)[static_cast<std::size_t>(r)] = at(w_.solution, w_.position_of_row[static_cast<std::size_t>(r)]);
  }
  // Largest step in (0, 1] keeping p + a d at least (1 - tau) of the way from its bounds.
  double primal_step_limit(const std::vector<double>& d) const {
    double a = 1.0;
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      if (w_.has_lo[jj] && d[jj] < 0.0) a = std::min(a, -tau_ * (w_.p[jj] - w_.lo[jj]) / d[jj]);
      if (w_.has_hi[jj] && d[jj] > 0.0) a = std::min(a, tau_ * (w_.hi[jj] - w_.p[jj]) / d[jj]);
    }
    return a;
  }
  double dual_step_limit() const {
    double a = 1.0;
    for (int j = 0; j < w_.np; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      if (w_.has_lo[jj] && w_.dzl[jj] < 0.0) a = std::min(a, -tau_ * w_.zl[jj] / w_.dzl[jj]);
      if (w_.has_hi[jj] && w_.dzu[jj] < 0.0) a = std::min(a, -tau_ * w_.zu[jj] / w_.dzu[jj]);
    }
    return a;
  }
  void log(int iteration, double f, const Errors& e, double alpha) {
    if (options_.print_level <= 0 && options_.output_file.empty()) return;
    char line[200];
    std::snprintf(line, sizeof line,
                  "%4d  f %.10e  inf_pr %.2e  inf_du %.2e  compl %.2e  mu %.1e  dw %.1e  alpha %.2e\n", iteration, f,
                  e.primal, e.dual, e.complementarity, mu_, delta_w_, alpha);
    if (options_.print_level > 0) std::fputs(line, stderr);
    log_ += line;
  }

  // solve's steps, in order.
  bool start(const Eigen::VectorXd& x0, const Duals* duals, double& f);
  void place(std::size_t j, double value, double l, double u, double push);
  void start_multipliers(bool warm, const Duals* duals);
  std::optional<Stop> stop_test(const Errors& e, int iteration);
  bool at_rounding_floor(const Errors& e);
  void update_barrier();
  bool newton_step();
  Merit merit_of_step(double f);
  bool line_search(const Merit& m, double& alpha, double& f_trial);
  bool second_order_correction(double alpha, double bar, double& f_trial);
  void take_step(double alpha);
  SolveResult finish(const Stop& stop, double f, int iterations);

  Workspace& w_;
  Nlp& nlp_;
  const SolverOptions& options_;
  double objective_scale_ = 1.0;
  double mu_ = kColdMu, tau_ = kTauMin, nu_ = 0.0;
  double delta_w_ = 0.0, delta_c_ = 0.0, last_delta_w_ = 0.0;
  int acceptable_in_a_row_ = 0;
  double best_floor_error_ = kInfinity;  // at_rounding_floor's state
  int floor_iterations_ = 0;
  std::chrono::steady_clock::time_point clock_start_;
  std::string log_;
};

// The solver's loop, step by step: stop tests, barrier update, the Newton step,
// the merit function, the backtracking line search, the accepted step.
SolveResult Run::solve(const Eigen::VectorXd& x0, const Duals* duals) {
  clock_start_ = std::chrono::steady_clock::now();
  if (x0.size() != w_.n)
    return finish({SolveStatus::failed, "Invalid_Problem_Definition", "start point has the wrong size"}, 0.0, 0);
  double f = 0.0;
  if (!start(x0, duals, f))
    return finish({SolveStatus::failed, "Invalid_Number_Detected", "the start point evaluates to a non-finite value"},
                  f, 0);
  double alpha = 0.0;
  for (int iteration = 0;; ++iteration) {
    update_dual_residual();
    const Errors e = errors(0.0);
    log(iteration, f, e, alpha);
    if (const std::optional<Stop> stop = stop_test(e, iteration)) return finish(*stop, f, iteration);
    update_barrier();
    if (!newton_step())
      return finish(
          {SolveStatus::failed, "Error_In_Step_Computation", "no inertia correction made the KKT matrix factorisable"},
          f, iteration);
    const Merit merit = merit_of_step(f);
    double f_trial = 0.0;
    if (!line_search(merit, alpha, f_trial)) {
      evaluate_values(w_.p, f, w_.c);                                            // the NLP back at the last iterate
      if (e.scaled <= kAcceptableTolerance && e.primal <= kConstraintViolation)  // rounding, not a bad point
        return finish({SolveStatus::acceptable, "Solved_To_Acceptable_Level",
                       "no further progress below the acceptable tolerance"},
                      f, iteration);
      return finish({SolveStatus::failed, "Search_Direction_Becomes_Too_Small",
                     "the line search found no acceptable step (no restoration phase)"},
                    f, iteration);
    }
    take_step(alpha);
    f = f_trial;
  }
}

SolveResult Run::finish(const Stop& stop, double f, int iterations) {
  SolveResult result;
  result.details.solver = "calmride";
  result.status = stop.status;
  result.details.status = stop.name;
  result.message = stop.message;
  result.iterations = iterations;
  result.objective = f / objective_scale_;
  result.x = Eigen::Map<const Eigen::VectorXd>(w_.x.data(), w_.n);
  result.multipliers.resize(w_.m);
  for (int r = 0; r < w_.m; ++r) result.multipliers(r) = at(w_.lambda, r) * at(w_.row_scale, r) / objective_scale_;
  result.bound_lower = Eigen::VectorXd::Zero(w_.n);
  result.bound_upper = Eigen::VectorXd::Zero(w_.n);
  for (int j = 0; j < w_.np; ++j)
    if (const int i = at(w_.variable_of_primal, j); i >= 0) {
      const auto jj = static_cast<std::size_t>(j);
      result.bound_lower(i) = w_.has_lo[jj] ? w_.zl[jj] / objective_scale_ : 0.0;
      result.bound_upper(i) = w_.has_hi[jj] ? w_.zu[jj] / objective_scale_ : 0.0;
    }
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count();
  if (!options_.output_file.empty())
    std::ofstream(options_.output_file) << log_ << stop.name << ": " << stop.message << "\n";
  return result;
}

// Primal unknown j at `value`, pushed inside [l, u] by `push` (relative, and at most that fraction of the box).
void Run::place(std::size_t j, double value, double l, double u, double push) {
  w_.has_lo[j] = l > -kInfinity, w_.has_hi[j] = u < kInfinity;
  w_.lo[j] = l, w_.hi[j] = u;
  double lo_push = push * std::max(1.0, std::abs(l)), hi_push = push * std::max(1.0, std::abs(u));
  if (w_.has_lo[j] && w_.has_hi[j])
    lo_push = std::min(lo_push, push * (u - l)), hi_push = std::min(hi_push, push * (u - l));
  if (w_.has_lo[j]) value = std::max(value, l + lo_push);
  if (w_.has_hi[j]) value = std::min(value, u - hi_push);
  w_.p[j] = value;
}

// Start point: fixed variables at their value, the others and the slacks pushed inside
// their bounds; scaling; values, first derivatives and multipliers there. False if
// the point evaluates to a non-finite value.
bool Run::start(const Eigen::VectorXd& x0, const Duals* duals, double& f) {
  const bool warm = options_.warm_start;
  const bool dual_start =
      warm && duals && duals->constraints.size() == w_.m && duals->lower.size() == w_.n && duals->upper.size() == w_.n;
  const double push = warm ? kWarmPush : kColdPush;
  mu_ = dual_start ? kWarmDualMu : warm ? kWarmMu : kColdMu;
  tau_ = std::max(kTauMin, 1.0 - mu_);
  for (int i = 0; i < w_.n; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    w_.x[ii] = w_.primal_of_variable[ii] < 0 ? w_.x_lo[ii] : x0(i);
  }
  for (int j = 0; j < w_.np; ++j)
    if (const int i = at(w_.variable_of_primal, j); i >= 0)
      place(static_cast<std::size_t>(j), x0(i), at(w_.x_lo, i), at(w_.x_hi, i), push);
  scatter(w_.p);
  nlp_.set_point(w_.x.data());
  choose_scaling();
  for (int r = 0; r < w_.m; ++r) {
    const auto rr = static_cast<std::size_t>(r);
    if (w_.g_lo[rr] > -kInfinity) w_.g_lo[rr] *= w_.row_scale[rr];
    if (w_.g_hi[rr] < kInfinity) w_.g_hi[rr] *= w_.row_scale[rr];
  }
  nlp_.constraints(w_.g.data());
  for (int r = 0; r < w_.m; ++r) {
    const auto rr = static_cast<std::size_t>(r);
    w_.g[rr] *= w_.row_scale[rr];
    if (const int sl = w_.slack_of_row[rr]; sl >= 0)
      place(static_cast<std::size_t>(sl), w_.g[rr], w_.g_lo[rr], w_.g_hi[rr], push);
  }
  if (!evaluate_values(w_.p, f, w_.c)) return false;
  evaluate_first_derivatives();
  start_multipliers(warm, dual_start ? duals : nullptr);
  return true;
}

// Bound multipliers: centred (mu / slack) on warm starts, at least the given ones; 1 on
// cold starts. Constraint multipliers: the given ones, else 0 (on the planning problems a
// least-squares estimate, one more factorisation, changed no solve's iteration count).
void Run::start_multipliers(bool warm, const Duals* duals) {
  for (int j = 0; j < w_.np; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const int i = w_.variable_of_primal[jj];
    // Given multipliers are the NLP's: scaled with the objective here.
    const double given_lo = duals && i >= 0 ? objective_scale_ * duals->lower(i) : 0.0;
    const double given_hi = duals && i >= 0 ? objective_scale_ * duals->upper(i) : 0.0;
    w_.zl[jj] = !w_.has_lo[jj] ? 0.0 : warm ? std::max(given_lo, mu_ / (w_.p[jj] - w_.lo[jj])) : 1.0;
    w_.zu[jj] = !w_.has_hi[jj] ? 0.0 : warm ? std::max(given_hi, mu_ / (w_.hi[jj] - w_.p[jj])) : 1.0;
  }
  for (int r = 0; r < w_.m; ++r) {
    const auto rr = static_cast<std::size_t>(r);
    w_.lambda[rr] = duals ? duals->constraints(r) * objective_scale_ / w_.row_scale[rr] : 0.0;
  }
}

// Converged, acceptable (kAcceptableIterations in a row), or out of iterations or time.
std::optional<Run::Stop> Run::stop_test(const Errors& e, int iteration) {
  if (e.scaled <= options_.tolerance && e.dual <= kDualInfeasibility && e.primal <= kConstraintViolation &&
      e.complementarity <= kComplementarity)
    return Stop{SolveStatus::converged, "Solve_Succeeded", "converged"};
  acceptable_in_a_row_ =
      e.scaled <= kAcceptableTolerance && e.primal <= kAcceptableViolation ? acceptable_in_a_row_ + 1 : 0;
  if (acceptable_in_a_row_ >= kAcceptableIterations)
    return Stop{SolveStatus::acceptable, "Solved_To_Acceptable_Level",
                "converged to the acceptable tolerance; the tight one is below rounding"};
  if (at_rounding_floor(e))
    return Stop{SolveStatus::acceptable, "Solved_To_Acceptable_Level",
                "converged to the acceptable tolerance; the error stopped falling, the barrier below it (rounding)"};
  if (iteration >= options_.max_iterations)
    return Stop{SolveStatus::iteration_limit, "Maximum_Iterations_Exceeded", "iteration limit reached"};
  if (std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count() > options_.max_cpu_time)
    return Stop{SolveStatus::time_limit, "Maximum_CpuTime_Exceeded", "time limit reached"};
  return std::nullopt;
}

// kFloorIterations iterations that are acceptable, with the barrier below the error,
// without the error falling below half its best: it is at its rounding floor (on long
// routes above the tight tolerance), and Ipopt's 15 acceptable iterations in a row
// would change nothing. An iteration outside (a rounding excursion) does not count.
bool Run::at_rounding_floor(const Errors& e) {
  const bool floor_regime = mu_ <= e.scaled && e.scaled <= kAcceptableTolerance && e.primal <= kConstraintViolation &&
                            e.complementarity <= kComplementarity && e.dual <= kDualInfeasibility;
  if (!floor_regime) return false;
  if (e.scaled < 0.5 * best_floor_error_)
    best_floor_error_ = e.scaled, floor_iterations_ = 0;
  else
    ++floor_iterations_;
  return floor_iterations_ >= kFloorIterations;
}

// As often as the barrier problem is solved to kappa_eps mu, down to a tenth of the tolerance.
void Run::update_barrier() {
  const double mu_min = options_.tolerance / 10.0;
  for (Errors em = errors(mu_); em.scaled <= kKappaEpsilon * mu_ && mu_ > mu_min; em = errors(mu_)) {
    mu_ = std::max(mu_min, std::min(kKappaMu * mu_, std::pow(mu_, kThetaMu)));
    tau_ = std::max(kTauMin, 1.0 - mu_);
  }
}

// The primal-dual direction (dp, dlambda) from the KKT system, then the bound
// multipliers' (dzl, dzu). False if no inertia correction made it factorisable.
bool Run::newton_step() {
  for (int r = 0; r < w_.m; ++r) at(w_.lambda_unscaled, r) = at(w_.lambda, r) * at(w_.row_scale, r);
  nlp_.hessian(objective_scale_, w_.lambda_unscaled.data(), w_.hess_values.data());
  if (!factor_with_inertia_correction()) return false;
  set_rhs(w_.c);
  solve_kkt();
  read_solution(w_.dp, &w_.dlambda);
  for (int j = 0; j < w_.np; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    if (w_.has_lo[jj]) {
      const double s = w_.p[jj] - w_.lo[jj];
      w_.dzl[jj] = mu_ / s - w_.zl[jj] - w_.zl[jj] / s * w_.dp[jj];
    }
    if (w_.has_hi[jj]) {
      const double s = w_.hi[jj] - w_.p[jj];
      w_.dzu[jj] = mu_ / s - w_.zu[jj] + w_.zu[jj] / s * w_.dp[jj];
    }
  }
  return true;
}

// The l1 merit phi_mu + nu |c|_1 at the iterate and its slope along dp; nu grows until
// the step predicts a decrease.
Run::Merit Run::merit_of_step(double f) {
  double gphi_dp = 0.0, dp_r = 0.0;
  for (int j = 0; j < w_.np; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    double gphi = w_.grad_p[jj];
    if (w_.has_lo[jj]) gphi -= mu_ / (w_.p[jj] - w_.lo[jj]);
    if (w_.has_hi[jj]) gphi += mu_ / (w_.hi[jj] - w_.p[jj]);
    gphi_dp += gphi * w_.dp[jj];
    dp_r += (gphi + w_.jt_lambda[jj]) * w_.dp[jj];
  }
  times(w_.dp, w_.jd);
  double jd_dl = 0.0;
  for (int r = 0; r < w_.m; ++r) jd_dl += at(w_.jd, r) * at(w_.dlambda, r);
  const double curvature = std::max(0.0, -dp_r - jd_dl);  // dp^T (W + Sigma + dw) dp
  Merit m;
  m.c1 = one_norm(w_.c);
  if (m.c1 > 0.0) nu_ = std::max(nu_, (gphi_dp + 0.5 * curvature) / ((1.0 - kRho) * m.c1));
  m.value = barrier(w_.p, f) + nu_ * m.c1;
  m.slope = gphi_dp - nu_ * m.c1;
  // Tiny steps (relative to the iterate) are taken whole: the merit cannot tell them apart.
  double largest = 0.0;
  for (int j = 0; j < w_.np; ++j) largest = std::max(largest, std::abs(at(w_.dp, j)) / (1.0 + std::abs(at(w_.p, j))));
  m.tiny = largest < 10.0 * kEps;
  return m;
}

// Backtracking from the fraction-to-the-boundary step, halving, with a second-order
// correction on the first trial when the constraints got worse. On success p_trial,
// c_trial and f_trial hold the accepted point and alpha its step.
bool Run::line_search(const Merit& m, double& alpha, double& f_trial) {
  alpha = primal_step_limit(w_.dp);
  for (int trial = 0; alpha >= kMinStep; ++trial, alpha *= 0.5) {
    for (int j = 0; j < w_.np; ++j) at(w_.p_trial, j) = at(w_.p, j) + alpha * at(w_.dp, j);
    if (!evaluate_values(w_.p_trial, f_trial, w_.c_trial)) continue;
    const double bar = m.value + kArmijo * alpha * m.slope, slack = 10.0 * kEps * std::abs(m.value);
    if (m.tiny || barrier(w_.p_trial, f_trial) + nu_ * one_norm(w_.c_trial) <= bar + slack) return true;
    if (trial == 0 && one_norm(w_.c_trial) >= m.c1 && second_order_correction(alpha, bar + slack, f_trial)) return true;
  }
  return false;
}

// The step that also cancels the constraints' second-order change at the trial point;
// true if the corrected point meets `bar` (the multipliers then take the original step).
bool Run::second_order_correction(double alpha, double bar, double& f_trial) {
  for (int r = 0; r < w_.m; ++r) at(w_.c_trial, r) += alpha * at(w_.c, r);
  set_rhs(w_.c_trial);
  solve_kkt();
  std::vector<double>& dsoc = w_.p_trial;  // reused: the corrected step, then the point
  read_solution(dsoc, nullptr);
  const double a_soc = primal_step_limit(dsoc);
  for (int j = 0; j < w_.np; ++j) at(dsoc, j) = at(w_.p, j) + a_soc * at(dsoc, j);
  return evaluate_values(dsoc, f_trial, w_.c_trial) && barrier(dsoc, f_trial) + nu_ * one_norm(w_.c_trial) <= bar;
}

// Accept: the primal point (evaluated at p_trial), the constraint multipliers with alpha,
// the bound multipliers with their own step (kept within kKappaSigma of mu / slack).
void Run::take_step(double alpha) {
  std::swap(w_.p, w_.p_trial);
  std::swap(w_.c, w_.c_trial);
  for (int r = 0; r < w_.m; ++r) at(w_.lambda, r) += alpha * at(w_.dlambda, r);
  const double alpha_z = dual_step_limit();
  for (int j = 0; j < w_.np; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    if (w_.has_lo[jj]) {
      const double s = w_.p[jj] - w_.lo[jj], z = w_.zl[jj] + alpha_z * w_.dzl[jj];
      w_.zl[jj] = std::clamp(z, mu_ / (kKappaSigma * s), kKappaSigma * mu_ / s);
    }
    if (w_.has_hi[jj]) {
      const double s = w_.hi[jj] - w_.p[jj], z = w_.zu[jj] + alpha_z * w_.dzu[jj];
      w_.zu[jj] = std::clamp(z, mu_ / (kKappaSigma * s), kKappaSigma * mu_ / s);
    }
  }
  evaluate_first_derivatives();
}

}  // namespace

SolveResult InteriorPointSolver::do_solve(Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                                          const Duals* duals) const {
  Eigen::VectorXd xl, xu, gl, gu;
  nlp.bounds(xl, xu, gl, gu);
  std::vector<char> kind = shape_kind(xl, xu, gl, gu);
  // The cached structure when it fits and no other thread holds it; else a private one.
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  std::unique_ptr<InteriorPointWorkspace> own;
  InteriorPointWorkspace* w = nullptr;
  if (lock.owns_lock()) {
    auto hit = std::find_if(cached_.begin(), cached_.end(), [&](const auto& c) { return c->matches(nlp, kind); });
    if (hit == cached_.end()) {
      if (cached_.size() == kCachedShapes) cached_.pop_back();
      auto fresh = std::make_unique<InteriorPointWorkspace>();
      fresh->build(nlp, std::move(kind));
      cached_.insert(cached_.begin(), std::move(fresh));
    } else if (hit != cached_.begin()) {
      std::rotate(cached_.begin(), hit, hit + 1);  // most recently used first
    }
    w = cached_.front().get();
  } else {
    own = std::make_unique<InteriorPointWorkspace>();
    own->build(nlp, std::move(kind));
    w = own.get();
  }
  std::copy(xl.data(), xl.data() + w->n, w->x_lo.begin());
  std::copy(xu.data(), xu.data() + w->n, w->x_hi.begin());
  std::copy(gl.data(), gl.data() + w->m, w->g_lo.begin());
  std::copy(gu.data(), gu.data() + w->m, w->g_hi.begin());
  return Run(*w, nlp, options).solve(x0, duals);
}

}  // namespace calmride::planner
