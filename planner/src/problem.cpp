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
  std::vector<int> local_index;  // [k * local + i] -> global variable, -1 if constant
  std::vector<MatrixEntry> jacobian_structure, hessian_structure;
  std::vector<int> hessian_position;           // [k * local^2 + i * local + j] -> entry, -1 if none
  std::vector<std::array<int, 3>> terminal_position;  // per terminal block: (0,0), (1,0), (1,1)

  std::vector<double> x, z;  // the point; one segment's local variables (scratch)
  bool have_values = false, have_derivatives = false;
  std::vector<double> cost, next;                    // per segment: c_k, next states
  std::vector<double> cost_grad, next_grad;          // [k][i], [k][r][i]
  std::vector<internal::SegmentJets> jets;           // per segment, at the point
  std::vector<double> block;                         // one segment's Lagrangian Hessian (scratch)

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
  void evaluate_values();
  void evaluate_derivatives();
  double terminal_value(int stations) const;
};

// Hessian: the union of the local blocks and the terminal blocks (lower
// triangle), declared once; each block entry learns its position.
void PlanningProblem::Assembly::place_hessian(int stations) {
  const int L = local, segments = this->segments();
  using Key = std::pair<int, int>;  // (row, col), row >= col
  std::vector<Key> keys;
  auto key = [](int i, int j) { return Key(std::max(i, j), std::min(i, j)); };
  for (int k = 0; k < segments; ++k)
    for (int i = 0; i < L; ++i)
      for (int j = 0; j <= i; ++j) {
        const int gi = local_index[static_cast<std::size_t>(k * L + i)], gj = local_index[static_cast<std::size_t>(k * L + j)];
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
        const int gi = local_index[static_cast<std::size_t>(k * L + i)], gj = local_index[static_cast<std::size_t>(k * L + j)];
        if (gi >= 0 && gj >= 0) hessian_position[static_cast<std::size_t>((k * L + i) * L + j)] = lookup(gi, gj);
      }
  for (int b = 0; b < blocks; ++b) {
    const int s0 = terminal_state(stations, b, 0), s1 = terminal_state(stations, b, 1);
    terminal_position.push_back({lookup(s0, s0), lookup(s1, s0), lookup(s1, s1)});
  }
}

PlanningProblem::PlanningProblem(ProblemSetup setup)
    : assembly_(std::make_unique<Assembly>()), stations_(static_cast<int>(setup.centres.size())) {
  Assembly& a = *assembly_;
  a.setup = std::move(setup);
  const ProblemSetup& su = a.setup;
  const std::size_t n = su.centres.size();
  if (n < 2 || su.normals.size() != n || su.y_lo.size() != n || su.y_hi.size() != n ||
      su.v_lo.size() != n || su.v_hi.size() != n || su.centre_curvature.size() != n)
    throw std::invalid_argument("ProblemSetup: per-station arrays must all have N >= 2 entries");
  for (std::size_t k = 0; k < n; ++k)
    if (!(su.v_lo[k] > 0.0)) throw std::invalid_argument("ProblemSetup: speed bounds must be positive");
  a.terms = internal::make_terms(su);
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

  // The Hessian's placement depends only on N and the term set: receding-horizon
  // steps of one run share it (the last one placed is kept per thread).
  struct Placement {
    int stations = -1, local = -1, blocks = -1;
    std::vector<MatrixEntry> structure;
    std::vector<int> position;
    std::vector<std::array<int, 3>> terminal;
  };
  thread_local Placement cached;
  const int blocks = static_cast<int>(a.terms->terminal_blocks().size());
  if (cached.stations != stations_ || cached.local != a.local || cached.blocks != blocks) {
    a.place_hessian(stations_);
    cached = {stations_, a.local, blocks, a.hessian_structure, a.hessian_position, a.terminal_position};
  } else {
    a.hessian_structure = cached.structure, a.hessian_position = cached.position, a.terminal_position = cached.terminal;
  }
  a.x.assign(static_cast<std::size_t>(num_variables()), 0.0);
  a.z.assign(static_cast<std::size_t>(L), 0.0);
  const auto segs = static_cast<std::size_t>(segments), Ls = static_cast<std::size_t>(L), Ss = static_cast<std::size_t>(S);
  a.cost.assign(segs, 0.0);
  a.next.assign(segs * Ss, 0.0);
  a.cost_grad.assign(segs * Ls, 0.0);
  a.next_grad.assign(segs * Ss * Ls, 0.0);
  a.jets.resize(segs);
  a.block.assign(Ls * Ls, 0.0);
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
}

std::vector<Eigen::Vector2d> PlanningProblem::waypoints(const Eigen::VectorXd& x) const {
  std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(stations_));
  for (int k = 0; k < stations_; ++k)
    points[static_cast<std::size_t>(k)] = setup().centres[static_cast<std::size_t>(k)] + x(y_index(k)) * setup().normals[static_cast<std::size_t>(k)];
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
  for (int k = 0; k < segments(); ++k) {
    const auto kk = static_cast<std::size_t>(k);
    gather(k, x.data(), z.data());
    terms->values(k, z.data(), cost[kk], next.data() + kk * static_cast<std::size_t>(states));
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
    terms->first_derivatives(z.data(), jets[kk], cost[kk], &cost_grad[kk * L], next.data() + kk * S, next_grad.data() + kk * S * L);
  }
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
  return f;
}

void PlanningProblem::constraints(double* g) {
  Assembly& a = *assembly_;
  a.evaluate_values();
  for (int k = 0; k < a.segments(); ++k)
    for (int r = 0; r < a.states; ++r)
      g[a.states * k + r] = a.x[static_cast<std::size_t>(stride_ * (k + 1) + 2 + r)] - a.next[static_cast<std::size_t>(a.states * k + r)];
  if (end_rows_)
    g[a.states * a.segments()] = a.x[static_cast<std::size_t>(y_index(stations_ - 2))] - a.x[static_cast<std::size_t>(y_index(stations_ - 1))];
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
}

void PlanningProblem::hessian(double sigma, const double* lambda, double* values) {
  Assembly& a = *assembly_;
  a.evaluate_derivatives();
  std::fill(values, values + a.hessian_structure.size(), 0.0);
  const auto L = static_cast<std::size_t>(a.local), S = static_cast<std::size_t>(a.states);
  for (std::size_t k = 0; k < static_cast<std::size_t>(a.segments()); ++k) {
    a.gather(static_cast<int>(k), a.x.data(), a.z.data());
    a.terms->lagrangian_hessian(a.z.data(), a.jets[k], sigma, lambda + k * S, a.block.data());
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
}

}  // namespace calmride::planner
