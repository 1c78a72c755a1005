#pragma once
// Internal: the Ipopt TNLP that forwards to an Nlp. Exposed to the adapter's
// own tests only (they check structure and values without running Ipopt).
#include "calmride/planner/nlp.hpp"

#include <IpTNLP.hpp>

#include <cmath>

namespace calmride::planner::internal {

using Ipopt::Index;
using Ipopt::Number;

// Forwards Ipopt's callbacks to an Nlp; a new point is handed over only when Ipopt says new_x.
class TnlpAdapter final : public Ipopt::TNLP {
 public:
  // `duals`, if not null, start the multipliers (Ipopt asks for them with warm_start_init_point).
  TnlpAdapter(Nlp& nlp, const Eigen::VectorXd& x0, const Duals* duals = nullptr) : nlp_(nlp), x0_(x0), duals_(duals) {
    nlp_.bounds(x_lo_, x_hi_, g_lo_, g_hi_);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nlp_.num_variables();
    m = nlp_.num_constraints();
    nnz_jac = static_cast<Index>(nlp_.jacobian_structure().size());
    nnz_h = static_cast<Index>(nlp_.hessian_structure().size());
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) x_l[i] = x_lo_(i), x_u[i] = x_hi_(i);
    for (Index i = 0; i < m; ++i) g_l[i] = g_lo_(i), g_u[i] = g_hi_(i);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l, Number* z_u, Index m,
                          bool init_lambda, Number* lambda) override {
    if ((init_z || init_lambda) && !duals_) return false;
    if (init_z)
      for (Index i = 0; i < n; ++i) z_l[i] = duals_->lower(i), z_u[i] = duals_->upper(i);
    if (init_lambda)
      for (Index i = 0; i < m; ++i) lambda[i] = duals_->constraints(i);
    if (init_x)
      for (Index i = 0; i < n; ++i) x[i] = x0_(i);
    return true;
  }

  bool eval_f(Index, const Number* x, bool new_x, Number& f) override {
    if (new_x) nlp_.set_point(x);
    f = nlp_.objective();
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* x, bool new_x, Number* grad) override {
    if (new_x) nlp_.set_point(x);
    nlp_.gradient(grad);
    return true;
  }
  bool eval_g(Index, const Number* x, bool new_x, Index, Number* g) override {
    if (new_x) nlp_.set_point(x);
    nlp_.constraints(g);
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* rows, Index* cols, Number* values) override {
    if (!values) {
      Index e = 0;
      for (const MatrixEntry& entry : nlp_.jacobian_structure()) rows[e] = entry.row, cols[e] = entry.col, ++e;
      return true;
    }
    if (new_x) nlp_.set_point(x);
    nlp_.jacobian(values);
    return true;
  }
  bool eval_h(Index, const Number* x, bool new_x, Number sigma, Index, const Number* lambda, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    if (!values) {
      Index e = 0;
      for (const MatrixEntry& entry : nlp_.hessian_structure()) rows[e] = entry.row, cols[e] = entry.col, ++e;
      return true;
    }
    if (new_x) nlp_.set_point(x);
    nlp_.hessian(sigma, lambda, values);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_l, const Number* z_u, Index m,
                         const Number*, const Number* lambda, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_final_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    multipliers_ = m > 0 ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(lambda, m)) : Eigen::VectorXd();
    objective_ = obj_value;
    bound_lower_ = Eigen::Map<const Eigen::VectorXd>(z_l, n);
    bound_upper_ = Eigen::Map<const Eigen::VectorXd>(z_u, n);
  }

  const Eigen::VectorXd& final_point() const { return x_final_; }
  const Eigen::VectorXd& final_multipliers() const { return multipliers_; }
  double final_objective() const { return objective_; }
  const Eigen::VectorXd& final_bound_lower() const { return bound_lower_; }
  const Eigen::VectorXd& final_bound_upper() const { return bound_upper_; }

 private:
  Eigen::VectorXd x_final_, multipliers_, bound_lower_, bound_upper_;
  double objective_ = 0.0;
  Nlp& nlp_;
  Eigen::VectorXd x0_, x_lo_, x_hi_, g_lo_, g_hi_;
  const Duals* duals_;
};

}  // namespace calmride::planner::internal
