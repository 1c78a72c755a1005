#include "calmride/planner/problem.hpp"

#include "internal/names.hpp"
#include "internal/terms.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace calmride::planner {

const char* to_string(Objective objective) { return core::enum_name(objective_names, objective); }

// The problem's parts placed once into the fixed sparsity pattern, and the
// per-iterate caches of the segment blocks.
struct PlanningProblem::Assembly {
  ProblemSetup setup;
  std::unique_ptr<internal::SegmentTerms> terms;  // reads `setup`
  int states = 0, local = 0;                      // per station / per segment block
  std::vector<int> local_index;                   // [k * local + i] -> global variable, -1 if constant
  std::vector<MatrixEntry> jacobian_structure, hessian_structure;
  std::vector<int> hessian_position;                  // [k * local^2 + i * local + j] -> entry, -1 if none
  std::vector<std::array<int, 3>> terminal_position;  // per terminal block: (0,0), (1,0), (1,1)

  std::vector<double> x, z;  // the point; one segment's local variables (scratch)
  bool have_values = false, have_derivatives = false;
  std::vector<double> cost, next;            // per segment: c_k, next states
  std::vector<double> cost_grad, next_grad;  // [k][i], [k][r][i]
  std::vector<internal::SegmentJets> jets;   // per segment, at the point
  std::vector<double> block;                 // one segment's Lagrangian Hessian (scratch)
  // Limit rows and the jerk term need the plain kinematics per segment.
  std::vector<internal::SegmentKinematics<double>> kin;
  bool jerk = false;
  std::vector<int> pair_position;  // jerk term of segments (k, k+1): [k][7][7] -> Hessian entry, -1 if none
  // Union of two consecutive segments' kinematic variables: y_{k-1}, y_k, y_{k+1}, y_{k+2}, v_k, v_{k+1}, v_{k+2}.
  static constexpr int kPair = 7;
  static constexpr int kFirst[5] = {0, 1, 2, 4, 5}, kSecond[5] = {1, 2, 3, 5, 6};  // z5 of k, of k + 1, in the union
  static void pair_index(int k, int stride, int out[kPair]) {
    out[0] = k > 0 ? stride * (k - 1) : -1;
    for (int i = 1; i < 4; ++i) out[i] = stride * (k + i - 1);
    for (int i = 0; i < 3; ++i) out[4 + i] = stride * (k + i) + 1;
  }
  // The jerk term of segments (k, k+1): value, gradient and Hessian on the union (from the jets when `derivatives`).
  double jerk_term(int k, bool derivatives, Eigen::Matrix<double, kPair, 1>* grad,
                   Eigen::Matrix<double, kPair, kPair>* hess) const;
  // Per jerk pair at the point (evaluate_derivatives): gradient and Hessian on the union.
  std::vector<Eigen::Matrix<double, kPair, 1>> pair_grad;
  std::vector<Eigen::Matrix<double, kPair, kPair>> pair_hess;
  // f(k, union variables, gradient, Hessian) for every jerk pair.
  template <class F>
  void each_jerk_pair(F&& f) const {
    int u[kPair];
    for (int k = 0; k + 1 < segments(); ++k) {
      pair_index(k, 2 + states, u);
      f(k, u, pair_grad[static_cast<std::size_t>(k)], pair_hess[static_cast<std::size_t>(k)]);
    }
  }

  int segments() const { return static_cast<int>(setup.centres.size()) - 1; }
  int terminal_state(int stations, int b, int c) const { return (2 + states) * (stations - 1) + 2 + 2 * b + c; }
  // Segment k's local variables from the point x (constants as 0).
  void gather(int k, const double* point, double* local_values) const {
    for (int i = 0; i < local; ++i) {
      const int g = local_index[static_cast<std::size_t>(k * local + i)];
      local_values[i] = g >= 0 ? point[g] : 0.0;
    }
  }
  void place_hessian(int stations);
  // The Hessian's placement depends only on N and the term set: receding-horizon
  // steps of one run share it (the last one placed is kept per thread).
  void place_hessian_shared(int stations);
  void size_buffers(int variables);  // the per-iterate caches
  void evaluate_values();
  void evaluate_derivatives();
  double terminal_value(int stations) const;
};

// Hessian: the union of the local blocks and the terminal blocks (lower
// triangle), declared once; each block entry learns its position.
void PlanningProblem::Assembly::place_hessian(int stations) {
  const int L = local, segments = this->segments(), stride = 2 + states;
  using Key = std::pair<int, int>;  // (row, col), row >= col
  std::vector<Key> keys;
  auto key = [](int i, int j) { return Key(std::max(i, j), std::min(i, j)); };
  if (jerk)
    for (int k = 0; k + 1 < segments; ++k) {
      int u[kPair];
      pair_index(k, stride, u);
      for (int i = 0; i < kPair; ++i)
        for (int j = 0; j <= i; ++j)
          if (u[i] >= 0 && u[j] >= 0) keys.push_back(key(u[i], u[j]));
    }
  for (int k = 0; k < segments; ++k)
    for (int i = 0; i < L; ++i)
      for (int j = 0; j <= i; ++j) {
        const int gi = local_index[static_cast<std::size_t>(k * L + i)],
                  gj = local_index[static_cast<std::size_t>(k * L + j)];
        if (gi >= 0 && gj >= 0) keys.push_back(key(gi, gj));
      }
  const int blocks = static_cast<int>(terms->terminal_blocks().size());
  for (int b = 0; b < blocks; ++b) {
    const int s0 = terminal_state(stations, b, 0), s1 = terminal_state(stations, b, 1);
    keys.push_back(key(s0, s0)), keys.push_back(key(s1, s0)), keys.push_back(key(s1, s1));
  }
  std::sort(keys.begin(), keys.end());  // by (row, col): deterministic
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (const Key& k : keys) hessian_structure.push_back({k.first, k.second});
  auto lookup = [&](int i, int j) {
    return static_cast<int>(std::lower_bound(keys.begin(), keys.end(), key(i, j)) - keys.begin());
  };
  hessian_position.assign(static_cast<std::size_t>(segments * L * L), -1);
  for (int k = 0; k < segments; ++k)
    for (int i = 0; i < L; ++i)
      for (int j = 0; j < L; ++j) {
        const int gi = local_index[static_cast<std::size_t>(k * L + i)],
                  gj = local_index[static_cast<std::size_t>(k * L + j)];
        if (gi >= 0 && gj >= 0) hessian_position[static_cast<std::size_t>((k * L + i) * L + j)] = lookup(gi, gj);
      }
  for (int b = 0; b < blocks; ++b) {
    const int s0 = terminal_state(stations, b, 0), s1 = terminal_state(stations, b, 1);
    terminal_position.push_back({lookup(s0, s0), lookup(s1, s0), lookup(s1, s1)});
  }
  pair_position.assign(jerk ? static_cast<std::size_t>(std::max(segments - 1, 0) * kPair * kPair) : 0, -1);
  if (jerk)
    for (int k = 0; k + 1 < segments; ++k) {
      int u[kPair];
      pair_index(k, stride, u);
      for (int i = 0; i < kPair; ++i)
        for (int j = 0; j < kPair; ++j)
          if (u[i] >= 0 && u[j] >= 0)
            pair_position[static_cast<std::size_t>((k * kPair + i) * kPair + j)] = lookup(u[i], u[j]);
    }
}

// P = w |u|^2 / tau with u = a_{k+1} - a_k (a = (a_x, a_y)) and tau = (dt_k + dt_{k+1}) / 2.
// P is positively homogeneous of degree 1 in (u, tau), so its Hessian in (u, tau) has
// rank 2: (2 w / tau) sum_c m_c m_c^T with m_c = grad u_c - (u_c / tau) grad tau. On the
// union: that, plus each of the six quantities' own Hessians times P's slope in it.
double PlanningProblem::Assembly::jerk_term(int k, bool derivatives, Eigen::Matrix<double, kPair, 1>* grad,
                                            Eigen::Matrix<double, kPair, kPair>* hess) const {
  const double w = setup.jerk_weight;
  const auto a = kin[static_cast<std::size_t>(k)], b = kin[static_cast<std::size_t>(k + 1)];
  const double ux = b.ax - a.ax, uy = b.ay - a.ay, tau = 0.5 * (a.dt + b.dt), e = ux * ux + uy * uy;
  const double value = w * e / tau;
  if (!derivatives) return value;
  const internal::SegmentJets& ja = jets[static_cast<std::size_t>(k)];
  const internal::SegmentJets& jb = jets[static_cast<std::size_t>(k + 1)];
  using Vector = Eigen::Matrix<double, kPair, 1>;
  auto on_union = [](const internal::Jet<internal::kKinematicVariables>& q, const int* map) {
    Vector g = Vector::Zero();
    for (int i = 0; i < 5; ++i) g(map[i]) = q.g(i);
    return g;
  };
  const Vector grad_ux = on_union(jb.ax, kSecond) - on_union(ja.ax, kFirst);
  const Vector grad_uy = on_union(jb.ay, kSecond) - on_union(ja.ay, kFirst);
  const Vector grad_tau = 0.5 * (on_union(ja.dt, kFirst) + on_union(jb.dt, kSecond));
  const double slope_u = 2.0 * w / tau, slope_tau = -w * e / (tau * tau);  // dP/du_c = slope_u u_c
  *grad = slope_u * (ux * grad_ux + uy * grad_uy) + slope_tau * grad_tau;
  const Vector mx = grad_ux - (ux / tau) * grad_tau, my = grad_uy - (uy / tau) * grad_tau;
  *hess = slope_u * (mx * mx.transpose() + my * my.transpose());
  // The quantities' own curvature: dP/dq_r times q_r's Hessian on its segment's five variables.
  const internal::Jet<internal::kKinematicVariables>* q[6] = {&ja.ax, &ja.ay, &ja.dt, &jb.ax, &jb.ay, &jb.dt};
  const double slope[6] = {-slope_u * ux, -slope_u * uy, 0.5 * slope_tau, slope_u * ux, slope_u * uy, 0.5 * slope_tau};
  for (int r = 0; r < 6; ++r) {
    const int* map = r < 3 ? kFirst : kSecond;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) (*hess)(map[i], map[j]) += slope[r] * q[r]->h(i, j);
  }
  return value;
}

namespace {
void check(const ProblemSetup& su) {
  const std::size_t n = su.centres.size();
  if (n < 2 || su.normals.size() != n || su.y_lo.size() != n || su.y_hi.size() != n || su.v_lo.size() != n ||
      su.v_hi.size() != n || su.centre_curvature.size() != n)
    throw std::invalid_argument("ProblemSetup: per-station arrays must all have N >= 2 entries");
  for (std::size_t k = 0; k < n; ++k)
    if (!(su.v_lo[k] > 0.0)) throw std::invalid_argument("ProblemSetup: speed bounds must be positive");
}
}  // namespace

void PlanningProblem::Assembly::place_hessian_shared(int stations) {
  // The Hessian's placement depends only on N and the term set: receding-horizon
  // steps of one run share it (the last one placed is kept per thread).
  struct Placement {
    int stations = -1, local = -1, blocks = -1;
    bool jerk = false;
    std::vector<int> pair;
    std::vector<MatrixEntry> structure;
    std::vector<int> position;
    std::vector<std::array<int, 3>> terminal;
  };
  thread_local Placement cached;
  const int blocks = static_cast<int>(terms->terminal_blocks().size());
  if (cached.stations != stations || cached.local != local || cached.blocks != blocks || cached.jerk != jerk) {
    place_hessian(stations);
    cached = {stations, local, blocks, jerk, pair_position, hessian_structure, hessian_position, terminal_position};
  } else {
    hessian_structure = cached.structure, hessian_position = cached.position, terminal_position = cached.terminal;
    pair_position = cached.pair;
  }
}

void PlanningProblem::Assembly::size_buffers(int variables) {
  x.assign(static_cast<std::size_t>(variables), 0.0);
  z.assign(static_cast<std::size_t>(local), 0.0);
  const auto segs = static_cast<std::size_t>(segments()), Ls = static_cast<std::size_t>(local),
             Ss = static_cast<std::size_t>(states);
  cost.assign(segs, 0.0);
  next.assign(segs * Ss, 0.0);
  cost_grad.assign(segs * Ls, 0.0);
  next_grad.assign(segs * Ss * Ls, 0.0);
  jets.resize(segs);
  kin.resize(segs);
  if (jerk) pair_grad.resize(segs - 1), pair_hess.resize(segs - 1);
  block.assign(Ls * Ls, 0.0);
}

PlanningProblem::PlanningProblem(ProblemSetup setup)
    : assembly_(std::make_unique<Assembly>()), stations_(static_cast<int>(setup.centres.size())) {
  Assembly& a = *assembly_;
  a.setup = std::move(setup);
  check(a.setup);
  a.terms = internal::make_terms(a.setup);
  a.states = a.terms->states();
  a.local = a.terms->local_size();
  stride_ = 2 + a.states;
  const int S = a.states, L = a.local, segments = a.segments();

  // Local blocks: [y_{k-1}, y_k, y_{k+1}, v_k, v_{k+1}, states at k].
  a.local_index.assign(static_cast<std::size_t>(segments * L), -1);
  for (int k = 0; k < segments; ++k) {
    int* idx = &a.local_index[static_cast<std::size_t>(k * L)];
    idx[0] = k > 0 ? y_index(k - 1) : -1;
    idx[1] = y_index(k);
    idx[2] = y_index(k + 1);
    idx[3] = v_index(k);
    idx[4] = v_index(k + 1);
    for (int r = 0; r < S; ++r) idx[internal::kKinematicVariables + r] = stride_ * k + 2 + r;
  }

  // Jacobian: row S k + r is x_{k+1,r} - next_r(z_k): the local block, then the identity entry.
  for (int k = 0; k < segments; ++k)
    for (int r = 0; r < S; ++r) {
      for (int i = 0; i < L; ++i)
        if (const int col = a.local_index[static_cast<std::size_t>(k * L + i)]; col >= 0)
          a.jacobian_structure.push_back({S * k + r, col});
      a.jacobian_structure.push_back({S * k + r, stride_ * (k + 1) + 2 + r});
    }

  // End row: y_{N-2} - y_{N-1} (linear: no Hessian entries).
  if (a.setup.equal_last_offsets) {
    if (stations_ < 3) throw std::invalid_argument("ProblemSetup: equal_last_offsets needs N >= 3 (y_0 is fixed)");
    end_rows_ = 1;
    const int row = S * segments;
    a.jacobian_structure.push_back({row, y_index(stations_ - 2)});
    a.jacobian_structure.push_back({row, y_index(stations_ - 1)});
  }

  // Limit rows: per segment, on its kinematic variables (the states do not enter).
  limit_rows_ = a.setup.constraints.rows();
  for (int k = 0; k < segments; ++k)
    for (int c = 0; c < limit_rows_; ++c)
      for (int i = 0; i < internal::kKinematicVariables; ++i)
        if (const int col = a.local_index[static_cast<std::size_t>(k * L + i)]; col >= 0)
          a.jacobian_structure.push_back({limit_row(k, c), col});
  a.jerk = a.setup.jerk_weight > 0.0 && segments >= 2;

  a.place_hessian_shared(stations_);
  a.size_buffers(num_variables());
}

PlanningProblem::~PlanningProblem() = default;
PlanningProblem::PlanningProblem(PlanningProblem&&) noexcept = default;
PlanningProblem& PlanningProblem::operator=(PlanningProblem&&) noexcept = default;

std::vector<int> PlanningProblem::variable_stages() const {
  std::vector<int> stages(static_cast<std::size_t>(num_variables()));
  for (int i = 0; i < num_variables(); ++i) stages[static_cast<std::size_t>(i)] = i / stride_;
  return stages;
}

std::vector<int> PlanningProblem::defined_variables() const {
  std::vector<int> defines(static_cast<std::size_t>(num_constraints()), -1);
  const int states = stride_ - 2;
  for (int k = 0; k + 1 < stations_; ++k)
    for (int r = 0; r < states; ++r) defines[static_cast<std::size_t>(states * k + r)] = stride_ * (k + 1) + 2 + r;
  return defines;
}

const ProblemSetup& PlanningProblem::setup() const { return assembly_->setup; }
const std::vector<MatrixEntry>& PlanningProblem::jacobian_structure() const { return assembly_->jacobian_structure; }
const std::vector<MatrixEntry>& PlanningProblem::hessian_structure() const { return assembly_->hessian_structure; }

void PlanningProblem::set_weight(double weight) {
  assembly_->setup.weight = weight;
  assembly_->have_values = assembly_->have_derivatives = false;
}

void PlanningProblem::bounds(Eigen::VectorXd& x_lo, Eigen::VectorXd& x_hi, Eigen::VectorXd& g_lo,
                             Eigen::VectorXd& g_hi) const {
  constexpr double kInf = 1e20;
  x_lo = Eigen::VectorXd::Constant(num_variables(), -kInf);
  x_hi = Eigen::VectorXd::Constant(num_variables(), kInf);
  for (int k = 0; k < stations_; ++k) {
    x_lo(y_index(k)) = setup().y_lo[static_cast<std::size_t>(k)];
    x_hi(y_index(k)) = setup().y_hi[static_cast<std::size_t>(k)];
    x_lo(v_index(k)) = setup().v_lo[static_cast<std::size_t>(k)];
    x_hi(v_index(k)) = setup().v_hi[static_cast<std::size_t>(k)];
  }
  std::vector<double> initial(static_cast<std::size_t>(stride_ - 2));
  assembly_->terms->initial_states(initial.data());
  for (int r = 0; r < stride_ - 2; ++r) x_lo(2 + r) = x_hi(2 + r) = initial[static_cast<std::size_t>(r)];
  g_lo = Eigen::VectorXd::Zero(num_constraints());
  g_hi = Eigen::VectorXd::Zero(num_constraints());
  const PlanConstraints& pc = setup().constraints;
  for (int k = 0; k + 1 < stations_; ++k) {
    int c = 0;
    // Rows normalised by their limit (values of order 1, as their multipliers start).
    if (pc.max_accel > 0.0)
      g_lo(limit_row(k, c)) = -kInf, g_hi(limit_row(k, c)) = 1.0, ++c;  // (a_x^2 + a_y^2) / max_accel^2
    if (pc.max_ax > 0.0) g_lo(limit_row(k, c)) = -1.0, g_hi(limit_row(k, c)) = 1.0, ++c;  // a_x / max_ax
    if (pc.max_ay > 0.0) g_lo(limit_row(k, c)) = -1.0, g_hi(limit_row(k, c)) = 1.0, ++c;  // a_y / max_ay
  }
}

std::vector<Eigen::Vector2d> PlanningProblem::waypoints(const Eigen::VectorXd& x) const {
  std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(stations_));
  for (int k = 0; k < stations_; ++k)
    points[static_cast<std::size_t>(k)] =
        setup().centres[static_cast<std::size_t>(k)] + x(y_index(k)) * setup().normals[static_cast<std::size_t>(k)];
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
    x(y_index(int(k))) = std::clamp(0.0, setup().y_lo[k], setup().y_hi[k]);
    const double curve_limit = std::sqrt(2.0 / std::max(std::abs(setup().centre_curvature[k]), 1e-6));
    v[k] = std::clamp(curve_limit, setup().v_lo[k], setup().v_hi[k]);
  }
  auto limit = [&](std::size_t from, std::size_t to) {
    const double d = (setup().centres[to] - setup().centres[from]).norm();
    v[to] = std::max(setup().v_lo[to], std::min(v[to], std::sqrt(v[from] * v[from] + 2.0 * 1.0 * d)));
  };
  for (std::size_t k = 0; k + 1 < n; ++k) limit(k, k + 1);
  for (std::size_t k = n - 1; k > 0; --k) limit(k, k - 1);
  // From a fixed start faster than that profile allows, brake at up to 3 m/s^2
  // rather than in one segment (which would start the solver tens of m/s^2 off
  // any acceleration limit).
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double d = (setup().centres[k + 1] - setup().centres[k]).norm();
    const double slowest = std::sqrt(std::max(0.0, v[k] * v[k] - 2.0 * 3.0 * d));
    v[k + 1] = std::min(setup().v_hi[k + 1], std::max(v[k + 1], slowest));
  }
  for (std::size_t k = 0; k < n; ++k) x(v_index(int(k))) = v[k];
  complete_states(x);
  return x;
}

void PlanningProblem::complete_states(Eigen::VectorXd& x) const {
  const Assembly& a = *assembly_;
  if (a.states == 0) return;
  a.terms->initial_states(x.data() + 2);
  std::vector<double> z(static_cast<std::size_t>(a.local)), next(static_cast<std::size_t>(a.states));
  double cost = 0.0;
  for (int k = 0; k < a.segments(); ++k) {
    a.gather(k, x.data(), z.data());
    a.terms->values(k, z.data(), cost, next.data());
    for (int r = 0; r < a.states; ++r) x(stride_ * (k + 1) + 2 + r) = next[static_cast<std::size_t>(r)];
  }
}

void PlanningProblem::set_point(const double* x) {
  std::copy(x, x + num_variables(), assembly_->x.begin());
  assembly_->have_values = assembly_->have_derivatives = false;
}

void PlanningProblem::Assembly::evaluate_values() {
  if (have_values) return;
  const bool need_kinematics = jerk || setup.constraints.rows() > 0;
  for (int k = 0; k < segments(); ++k) {
    const auto kk = static_cast<std::size_t>(k);
    gather(k, x.data(), z.data());
    terms->values(k, z.data(), cost[kk], next.data() + kk * static_cast<std::size_t>(states));
    if (need_kinematics) kin[kk] = terms->kinematics(k, z.data());
  }
  have_values = true;
}

void PlanningProblem::Assembly::evaluate_derivatives() {
  if (have_derivatives) return;
  const auto L = static_cast<std::size_t>(local), S = static_cast<std::size_t>(states);
  for (int k = 0; k < segments(); ++k) {
    const auto kk = static_cast<std::size_t>(k);
    gather(k, x.data(), z.data());
    jets[kk] = terms->jets(k, z.data());
    kin[kk].ax = jets[kk].ax.v, kin[kk].ay = jets[kk].ay.v, kin[kk].dt = jets[kk].dt.v;
    terms->first_derivatives(z.data(), jets[kk], cost[kk], &cost_grad[kk * L], next.data() + kk * S,
                             next_grad.data() + kk * S * L);
  }
  if (jerk)  // once per point: the gradient and the Hessian both read them
    for (int k = 0; k + 1 < segments(); ++k)
      jerk_term(k, true, &pair_grad[static_cast<std::size_t>(k)], &pair_hess[static_cast<std::size_t>(k)]);
  have_values = have_derivatives = true;
}

double PlanningProblem::Assembly::terminal_value(int stations) const {
  double value = 0.0;
  const auto& blocks = terms->terminal_blocks();
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    const Eigen::Vector2d s(x[static_cast<std::size_t>(terminal_state(stations, b, 0))],
                            x[static_cast<std::size_t>(terminal_state(stations, b, 1))]);
    value += s.dot(blocks[static_cast<std::size_t>(b)] * s);
  }
  return value;
}

double PlanningProblem::objective() {
  Assembly& a = *assembly_;
  a.evaluate_values();
  double f = a.terminal_value(stations_);
  for (double c : a.cost) f += c;
  if (a.jerk)
    for (int k = 0; k + 1 < a.segments(); ++k) f += a.jerk_term(k, false, nullptr, nullptr);
  return f;
}

void PlanningProblem::constraints(double* g) {
  Assembly& a = *assembly_;
  a.evaluate_values();
  for (int k = 0; k < a.segments(); ++k)
    for (int r = 0; r < a.states; ++r)
      g[a.states * k + r] =
          a.x[static_cast<std::size_t>(stride_ * (k + 1) + 2 + r)] - a.next[static_cast<std::size_t>(a.states * k + r)];
  if (end_rows_)
    g[a.states * a.segments()] =
        a.x[static_cast<std::size_t>(y_index(stations_ - 2))] - a.x[static_cast<std::size_t>(y_index(stations_ - 1))];
  const PlanConstraints& pc = a.setup.constraints;
  for (int k = 0; k < a.segments() && limit_rows_ > 0; ++k) {
    const auto& s = a.kin[static_cast<std::size_t>(k)];
    int c = 0;
    if (pc.max_accel > 0.0) g[limit_row(k, c++)] = (s.ax * s.ax + s.ay * s.ay) / (pc.max_accel * pc.max_accel);
    if (pc.max_ax > 0.0) g[limit_row(k, c++)] = s.ax / pc.max_ax;
    if (pc.max_ay > 0.0) g[limit_row(k, c++)] = s.ay / pc.max_ay;
  }
}

void PlanningProblem::gradient(double* grad) {
  Assembly& a = *assembly_;
  a.evaluate_derivatives();
  std::fill(grad, grad + num_variables(), 0.0);
  for (int k = 0; k < a.segments(); ++k)
    for (int i = 0; i < a.local; ++i)
      if (const int g = a.local_index[static_cast<std::size_t>(k * a.local + i)]; g >= 0)
        grad[g] += a.cost_grad[static_cast<std::size_t>(k * a.local + i)];
  const auto& blocks = a.terms->terminal_blocks();
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    const int i0 = a.terminal_state(stations_, b, 0), i1 = a.terminal_state(stations_, b, 1);
    const Eigen::Vector2d s(a.x[static_cast<std::size_t>(i0)], a.x[static_cast<std::size_t>(i1)]);
    const Eigen::Vector2d d = 2.0 * blocks[static_cast<std::size_t>(b)] * s;
    grad[i0] += d(0);
    grad[i1] += d(1);
  }
  if (a.jerk)
    a.each_jerk_pair([&](int, const int* u, const auto& g7, const auto&) {
      for (int i = 0; i < Assembly::kPair; ++i)
        if (u[i] >= 0) grad[u[i]] += g7(i);
    });
}

void PlanningProblem::jacobian(double* values) {
  Assembly& a = *assembly_;
  a.evaluate_derivatives();
  std::size_t e = 0;
  for (int k = 0; k < a.segments(); ++k)
    for (int r = 0; r < a.states; ++r) {
      for (int i = 0; i < a.local; ++i)
        if (a.local_index[static_cast<std::size_t>(k * a.local + i)] >= 0)
          values[e++] = -a.next_grad[static_cast<std::size_t>((k * a.states + r) * a.local + i)];
      values[e++] = 1.0;
    }
  if (end_rows_) values[e++] = 1.0, values[e++] = -1.0;
  // Limit rows, in the order of their structure: per segment and row, its kinematic variables.
  const PlanConstraints& pc = a.setup.constraints;
  for (int k = 0; k < a.segments() && limit_rows_ > 0; ++k) {
    const internal::SegmentJets& j = a.jets[static_cast<std::size_t>(k)];
    auto put = [&](const Eigen::Matrix<double, internal::kKinematicVariables, 1>& g) {
      for (int i = 0; i < internal::kKinematicVariables; ++i)
        if (a.local_index[static_cast<std::size_t>(k * a.local + i)] >= 0) values[e++] = g(i);
    };
    if (pc.max_accel > 0.0) put((2.0 * j.ax.v * j.ax.g + 2.0 * j.ay.v * j.ay.g) / (pc.max_accel * pc.max_accel));
    if (pc.max_ax > 0.0) put(j.ax.g / pc.max_ax);
    if (pc.max_ay > 0.0) put(j.ay.g / pc.max_ay);
  }
}

void PlanningProblem::hessian(double sigma, const double* lambda, double* values) {
  Assembly& a = *assembly_;
  a.evaluate_derivatives();
  std::fill(values, values + a.hessian_structure.size(), 0.0);
  const auto L = static_cast<std::size_t>(a.local), S = static_cast<std::size_t>(a.states);
  for (std::size_t k = 0; k < static_cast<std::size_t>(a.segments()); ++k) {
    a.gather(static_cast<int>(k), a.x.data(), a.z.data());
    a.terms->lagrangian_hessian(a.z.data(), a.jets[k], sigma, lambda + k * S, a.block.data());
    if (limit_rows_ > 0) add_limit_hessians(static_cast<int>(k), lambda, a.block.data());
    for (std::size_t i = 0; i < L; ++i)
      for (std::size_t j = 0; j <= i; ++j)
        if (const int pos = a.hessian_position[(k * L + i) * L + j]; pos >= 0) values[pos] += a.block[i * L + j];
  }
  const auto& blocks = a.terms->terminal_blocks();
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const Eigen::Matrix2d& q = blocks[b];
    const auto& pos = a.terminal_position[b];
    values[pos[0]] += 2.0 * sigma * q(0, 0);
    values[pos[1]] += 2.0 * sigma * q(1, 0);
    values[pos[2]] += 2.0 * sigma * q(1, 1);
  }
  if (a.jerk)
    a.each_jerk_pair([&](int k, const int* u, const auto&, const auto& h7) {
      for (int i = 0; i < Assembly::kPair; ++i)
        for (int j = 0; j <= i; ++j)  // the union's variables are distinct: each (i, j) is one entry
          if (u[i] >= 0 && u[j] >= 0)
            values[a.pair_position[static_cast<std::size_t>((k * Assembly::kPair + i) * Assembly::kPair + j)]] +=
                sigma * h7(i, j);
    });
}

// lambda-weighted Hessians of segment k's limit rows, added to its block's kinematic part.
void PlanningProblem::add_limit_hessians(int k, const double* lambda, double* block) const {
  const Assembly& a = *assembly_;
  const PlanConstraints& pc = a.setup.constraints;
  const internal::SegmentJets& j = a.jets[static_cast<std::size_t>(k)];
  constexpr int K = internal::kKinematicVariables;
  Eigen::Matrix<double, K, K> h = Eigen::Matrix<double, K, K>::Zero();
  int c = 0;
  if (pc.max_accel > 0.0)  // (a_x^2 + a_y^2) / max_accel^2
    h += lambda[limit_row(k, c++)] * 2.0 / (pc.max_accel * pc.max_accel) *
         (j.ax.g * j.ax.g.transpose() + j.ax.v * j.ax.h + j.ay.g * j.ay.g.transpose() + j.ay.v * j.ay.h);
  if (pc.max_ax > 0.0) h += lambda[limit_row(k, c++)] / pc.max_ax * j.ax.h;
  if (pc.max_ay > 0.0) h += lambda[limit_row(k, c++)] / pc.max_ay * j.ay.h;
  const int L = a.local;
  for (int r = 0; r < K; ++r)
    for (int q = 0; q < K; ++q) block[r * L + q] += h(r, q);
}

}  // namespace calmride::planner
