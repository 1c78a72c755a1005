#include "qp.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace calmride::tracking::internal {

void QpProblem::resize(int variables) {
  hessian.setZero(variables, variables);
  gradient.setZero(variables);
  rows.resize(0, variables);
  lower.resize(0), upper.resize(0);
  first.clear(), last.clear();
}

void QpProblem::add_row(int first_column, int last_column, double lower_bound, double upper_bound) {
  const int m = num_rows();
  rows.conservativeResize(m + 1, Eigen::NoChange);
  rows.row(m).setZero();
  lower.conservativeResize(m + 1), upper.conservativeResize(m + 1);
  lower(m) = lower_bound, upper(m) = upper_bound;
  first.push_back(first_column), last.push_back(last_column);
}

namespace {

// The one-sided constraints sign * (G x)_row - bound >= 0: lower sides with sign +1, upper with -1.
struct Side {
  int row;
  double sign, bound;
};

std::vector<Side> sides_of(const QpProblem& p) {
  std::vector<Side> sides;
  for (int i = 0; i < p.num_rows(); ++i) {
    if (std::isfinite(p.lower(i))) sides.push_back({i, 1.0, p.lower(i)});
    if (std::isfinite(p.upper(i))) sides.push_back({i, -1.0, -p.upper(i)});
  }
  return sides;
}

class InteriorPoint {
 public:
  InteriorPoint(const QpProblem& p, const QpOptions& o) : p_(p), o_(o), sides_(sides_of(p)), llt_(p.num_variables()) {
    const std::size_t m = sides_.size();
    s_.resize(m), z_.resize(m), ds_.resize(m), dz_.resize(m), rp_.resize(m), rc_.resize(m);
  }

  QpSolution run(const Eigen::VectorXd& start) {
    const int n = p_.num_variables();
    x_ = start.size() == n ? start : Eigen::VectorXd::Zero(n);
    const Eigen::VectorXd gx = p_.rows * x_;
    for (std::size_t j = 0; j < sides_.size();
         ++j) {  // a feasible-enough start: slacks and multipliers of order 1e-2..1
      s_[j] = std::max(value(j, gx), 1e-2);
      z_[j] = 1.0;
    }
    QpSolution out;
    for (out.iterations = 0; out.iterations < o_.max_iterations; ++out.iterations) {
      residuals();
      if (converged()) {
        out.status = core::MethodStatus::converged;
        break;
      }
      if (!factor()) {
        out.status = core::MethodStatus::factorisation_failed;
        break;
      }
      if (!newton_step()) {
        out.status = core::MethodStatus::stalled;
        break;
      }
    }
    out.x = x_;
    out.lower_multipliers = Eigen::VectorXd::Zero(p_.num_rows());
    out.upper_multipliers = Eigen::VectorXd::Zero(p_.num_rows());
    for (std::size_t j = 0; j < sides_.size(); ++j)
      (sides_[j].sign > 0 ? out.lower_multipliers : out.upper_multipliers)(sides_[j].row) = z_[j];
    return out;
  }

 private:
  double value(std::size_t j, const Eigen::VectorXd& gx) const {
    return sides_[j].sign * gx(sides_[j].row) - sides_[j].bound;
  }

  // r_d = H x + g - A' z, r_p = A x - b - s, mu = s'z / m.
  void residuals() {
    const Eigen::VectorXd gx = p_.rows * x_;
    per_row_.setZero(p_.num_rows());
    double sz = 0.0;
    for (std::size_t j = 0; j < sides_.size(); ++j) {
      per_row_(sides_[j].row) += sides_[j].sign * z_[j];
      rp_[j] = value(j, gx) - s_[j];
      sz += s_[j] * z_[j];
    }
    rd_ = p_.hessian * x_ + p_.gradient - p_.rows.transpose() * per_row_;
    mu_ = sides_.empty() ? 0.0 : sz / static_cast<double>(sides_.size());
  }

  bool converged() const {
    double bound_scale = 1.0;
    for (const Side& side : sides_) bound_scale = std::max(bound_scale, std::abs(side.bound));
    const double rp = sides_.empty() ? 0.0 : rp_.abs().maxCoeff();
    return rd_.cwiseAbs().maxCoeff() <= o_.tolerance * (1.0 + p_.gradient.cwiseAbs().maxCoeff()) &&
           rp <= o_.tolerance * bound_scale && mu_ <= o_.tolerance;
  }

  // (H + A' Z S^-1 A) once per iteration, rows accumulated over their nonzeros.
  bool factor() {
    normal_ = p_.hessian;
    weight_.setZero(p_.num_rows());
    for (std::size_t j = 0; j < sides_.size(); ++j) weight_(sides_[j].row) += z_[j] / s_[j];
    for (int i = 0; i < p_.num_rows(); ++i) {
      const int a = p_.first[static_cast<std::size_t>(i)], len = p_.last[static_cast<std::size_t>(i)] - a + 1;
      const auto r = p_.rows.row(i).segment(a, len);
      normal_.block(a, a, len, len).noalias() += weight_(i) * r.transpose() * r;
    }
    llt_.compute(normal_);
    return llt_.info() == Eigen::Success;
  }

  // The direction for complementarity residual rc_ (s z - target): dx, then ds and dz.
  void direction() {
    per_row_.setZero(p_.num_rows());
    for (std::size_t j = 0; j < sides_.size(); ++j)
      per_row_(sides_[j].row) += sides_[j].sign * (rc_[j] + z_[j] * rp_[j]) / s_[j];
    dx_ = llt_.solve(-rd_ - p_.rows.transpose() * per_row_);
    const Eigen::VectorXd gdx = p_.rows * dx_;
    for (std::size_t j = 0; j < sides_.size(); ++j) {
      ds_[j] = sides_[j].sign * gdx(sides_[j].row) + rp_[j];
      dz_[j] = -(rc_[j] + z_[j] * ds_[j]) / s_[j];
    }
  }

  double step_to_boundary() const {
    double alpha = 1.0;
    for (std::size_t j = 0; j < sides_.size(); ++j) {
      if (ds_[j] < 0.0) alpha = std::min(alpha, -s_[j] / ds_[j]);
      if (dz_[j] < 0.0) alpha = std::min(alpha, -z_[j] / dz_[j]);
    }
    return alpha;
  }

  // Mehrotra: an affine-scaling predictor sets the centring, the corrector adds its second-order term
  // (on the normal matrix factor() made); false when the step is too short to progress.
  bool newton_step() {
    for (std::size_t j = 0; j < sides_.size(); ++j) rc_[j] = s_[j] * z_[j];
    direction();
    const double alpha_affine = step_to_boundary();
    double mu_affine = 0.0;
    for (std::size_t j = 0; j < sides_.size(); ++j)
      mu_affine += (s_[j] + alpha_affine * ds_[j]) * (z_[j] + alpha_affine * dz_[j]);
    mu_affine /= std::max<double>(1.0, static_cast<double>(sides_.size()));
    const double sigma = mu_ > 0.0 ? std::pow(mu_affine / mu_, 3) : 0.0;
    for (std::size_t j = 0; j < sides_.size(); ++j) rc_[j] = s_[j] * z_[j] + ds_[j] * dz_[j] - sigma * mu_;
    direction();
    const double alpha = std::min(1.0, 0.995 * step_to_boundary());
    x_ += alpha * dx_;
    s_ += alpha * ds_, z_ += alpha * dz_;
    return alpha > 1e-12;
  }

  const QpProblem& p_;
  QpOptions o_;
  std::vector<Side> sides_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd normal_;
  Eigen::VectorXd x_, dx_, rd_, weight_, per_row_;  // per_row_: a sum over each row's sides
  Eigen::ArrayXd s_, z_, ds_, dz_, rp_, rc_;
  double mu_ = 0.0;
};

}  // namespace

QpSolution solve_qp(const QpProblem& problem, const Eigen::VectorXd& start, const QpOptions& options) {
  return InteriorPoint(problem, options).run(start);
}

}  // namespace calmride::tracking::internal
