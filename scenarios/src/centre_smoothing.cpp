#include "centre_smoothing.hpp"

#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>

namespace calmride::scenarios::internal {
namespace {

constexpr int kMaxActiveSetRounds = 60;
constexpr double kCurvatureWeight = 0.01;  // 1/m^2: the squared curvature against its squared rate

struct Samples {
  std::vector<Eigen::Vector2d> at, normal;  // on the polyline; its segment's left normal
  std::vector<CentreVertex> source;         // the segment's start point (width, limit, label)
};

// Every point and, between, points every ~spacing (each segment split evenly); a
// point closer than a quarter spacing to the one before is left out (the last kept).
Samples resampled(const std::vector<CentreVertex>& pts, double spacing) {
  Samples s;
  const auto add = [&](const Eigen::Vector2d& at, const Eigen::Vector2d& normal, const CentreVertex& from) {
    if (!s.at.empty() && (at - s.at.back()).norm() < 0.25 * spacing) return;
    s.at.push_back(at), s.normal.push_back(normal), s.source.push_back(from);
  };
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d d = pts[i + 1].at - pts[i].at;
    const double length = d.norm();
    const int n = std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
    const Eigen::Vector2d normal(-d.y() / length, d.x() / length);
    for (int k = 0; k < n; ++k) add(pts[i].at + d * (static_cast<double>(k) / n), normal, pts[i]);
  }
  if ((pts.back().at - s.at.back()).norm() < 0.25 * spacing && s.at.size() > 1)
    s.at.pop_back(), s.normal.pop_back(), s.source.pop_back();
  s.at.push_back(pts.back().at), s.normal.push_back(s.normal.back()), s.source.push_back(pts.back());
  return s;
}

// A term of the objective: (constant + sum of coefficient x e_index)^2.
struct Term {
  double constant = 0.0;
  std::vector<std::pair<int, double>> coefficients;
};

// The curvature at sample j (1/m), linear in e: the normal component of the second
// difference on the uneven spacing around P_j = Q_j + e_j N_j.
Term curvature_at(const Samples& s, int j) {
  const auto at = [&](int i) { return s.at[static_cast<std::size_t>(i)]; };
  const Eigen::Vector2d& normal = s.normal[static_cast<std::size_t>(j)];
  const double h1 = (at(j) - at(j - 1)).norm(), h2 = (at(j + 1) - at(j)).norm();
  const double w[3] = {2.0 / (h1 * (h1 + h2)), -2.0 / (h1 * h2), 2.0 / (h2 * (h1 + h2))};
  Term t;
  for (int a = 0; a < 3; ++a) {
    t.constant += w[a] * normal.dot(at(j - 1 + a));
    t.coefficients.emplace_back(j - 1 + a, w[a] * normal.dot(s.normal[static_cast<std::size_t>(j - 1 + a)]));
  }
  return t;
}

Term scaled(Term t, double factor) {
  t.constant *= factor;
  for (auto& c : t.coefficients) c.second *= factor;
  return t;
}

// The objective's Hessian H and gradient g at e = 0: the integral of the squared rate
// of curvature, sum (kappa_j+1 - kappa_j)^2 / ds, plus kCurvatureWeight x that of the
// squared curvature, sum kappa_j^2 ds: smooth curvature first, little of it second.
void normal_equations(const Samples& s, Eigen::SparseMatrix<double>& h, Eigen::VectorXd& g) {
  const int n = static_cast<int>(s.at.size());
  const auto ds = [&](int j) {
    return 0.5 * (s.at[static_cast<std::size_t>(j + 1)] - s.at[static_cast<std::size_t>(j - 1)]).norm();
  };
  std::vector<Term> terms;
  std::vector<Term> kappa(static_cast<std::size_t>(n));
  for (int j = 1; j + 1 < n; ++j) {
    kappa[static_cast<std::size_t>(j)] = curvature_at(s, j);
    terms.push_back(scaled(kappa[static_cast<std::size_t>(j)], std::sqrt(kCurvatureWeight * ds(j))));
  }
  for (int j = 1; j + 2 < n; ++j) {
    Term rate = scaled(kappa[static_cast<std::size_t>(j + 1)], 1.0);
    const Term& before = kappa[static_cast<std::size_t>(j)];
    rate.constant -= before.constant;
    for (const auto& [i, c] : before.coefficients) rate.coefficients.emplace_back(i, -c);
    const double step = (s.at[static_cast<std::size_t>(j + 1)] - s.at[static_cast<std::size_t>(j)]).norm();
    terms.push_back(scaled(rate, 1.0 / std::sqrt(step)));
  }
  std::vector<Eigen::Triplet<double>> entries;
  g = Eigen::VectorXd::Zero(n);
  for (const Term& t : terms)
    for (const auto& [i, ci] : t.coefficients) {
      g[i] += ci * t.constant;
      for (const auto& [k, ck] : t.coefficients) entries.emplace_back(i, k, ci * ck);
    }
  for (int j = 0; j < n; ++j) entries.emplace_back(j, j, 1e-9);  // keeps the free system definite
  h.resize(n, n);
  h.setFromTriplets(entries.begin(), entries.end());
}

// e with the fixed entries (fixed[j] not NaN) at their values and the others solving
// the free rows of H e + g = 0 (one sparse LDLT).
Eigen::VectorXd solve_free(const Eigen::SparseMatrix<double>& h, const Eigen::VectorXd& g,
                           const std::vector<double>& fixed) {
  const int n = static_cast<int>(g.size());
  Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
  std::vector<int> position(static_cast<std::size_t>(n), -1), free;
  for (int j = 0; j < n; ++j) {
    if (std::isnan(fixed[static_cast<std::size_t>(j)]))
      position[static_cast<std::size_t>(j)] = static_cast<int>(free.size()), free.push_back(j);
    else
      e[j] = fixed[static_cast<std::size_t>(j)];
  }
  if (free.empty()) return e;
  Eigen::VectorXd rhs(static_cast<int>(free.size()));
  for (std::size_t k = 0; k < free.size(); ++k) rhs[static_cast<int>(k)] = -g[free[k]];
  std::vector<Eigen::Triplet<double>> entries;
  for (int col = 0; col < n; ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(h, col); it; ++it) {
      const int pr = position[static_cast<std::size_t>(it.row())], pc = position[static_cast<std::size_t>(col)];
      if (pr < 0) continue;
      if (pc >= 0)
        entries.emplace_back(pr, pc, it.value());
      else
        rhs[pr] -= it.value() * e[col];
    }
  Eigen::SparseMatrix<double> reduced(static_cast<int>(free.size()), static_cast<int>(free.size()));
  reduced.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(reduced);
  const Eigen::VectorXd x = ldlt.solve(rhs);
  for (std::size_t k = 0; k < free.size(); ++k) e[free[k]] = x[static_cast<int>(k)];
  return e;
}

// min 1/2 e'He + g'e over |e_j| <= band, e_0 = e_n-1 = 0, by the primal-dual active set
// method: with multipliers lambda = -(He + g), an entry is held at +band where
// lambda_j + c (e_j - band) > 0, at -band where lambda_j + c (e_j + band) < 0 (c: H's
// diagonal), free otherwise; until the sets repeat.
Eigen::VectorXd solve_in_band(const Eigen::SparseMatrix<double>& h, const Eigen::VectorXd& g, double band,
                              Smoothed& report) {
  const int n = static_cast<int>(g.size());
  std::vector<double> fixed(static_cast<std::size_t>(n), NAN);
  fixed.front() = fixed.back() = 0.0;
  Eigen::VectorXd e = solve_free(h, g, fixed);
  const Eigen::VectorXd c = h.diagonal();
  report.status = core::MethodStatus::iteration_limit;
  for (int round = 0; round < kMaxActiveSetRounds; ++round) {
    report.rounds = round + 1;
    const Eigen::VectorXd lambda = -(h * e + g);
    std::vector<double> next(static_cast<std::size_t>(n), NAN);
    next.front() = next.back() = 0.0;
    for (int j = 1; j + 1 < n; ++j) {
      const bool held = !std::isnan(fixed[static_cast<std::size_t>(j)]);
      const double l = held ? lambda[j] : 0.0;
      if (l + c[j] * (e[j] - band) > 0.0)
        next[static_cast<std::size_t>(j)] = band;
      else if (l + c[j] * (e[j] + band) < 0.0)
        next[static_cast<std::size_t>(j)] = -band;
    }
    const bool same = std::equal(next.begin(), next.end(), fixed.begin(),
                                 [](double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; });
    if (same) {
      report.status = core::MethodStatus::converged;
      break;
    }
    fixed = std::move(next);
    e = solve_free(h, g, fixed);
  }
  return e.cwiseMax(-band).cwiseMin(band);
}

}  // namespace

Smoothed smoothest_within(const std::vector<CentreVertex>& points, const Smoothing& smoothing) {
  const Samples s = resampled(points, smoothing.spacing);
  Eigen::SparseMatrix<double> h;
  Eigen::VectorXd g;
  normal_equations(s, h, g);
  Smoothed result;
  const Eigen::VectorXd e = solve_in_band(h, g, smoothing.band, result);
  std::vector<CentreVertex>& out = result.points;
  for (std::size_t j = 0; j < s.at.size(); ++j) {
    CentreVertex v = s.source[j];
    v.at = s.at[j] + e[static_cast<int>(j)] * s.normal[j];
    out.push_back(v);
  }
  // Headings from the dense points (the circle through each and its neighbours), so a
  // line through a few of them still leaves each in the smooth line's direction.
  for (std::size_t j = 0; j < out.size(); ++j) {
    const std::size_t a = j == 0 ? 0 : j - 1, b = std::min(j + 1, out.size() - 1);
    const Eigen::Vector2d before = out[j == 0 ? 1 : j].at - out[a].at, after = out[b].at - out[b == j ? j - 1 : j].at;
    const double c0 = std::atan2(before.y(), before.x()), c1 = std::atan2(after.y(), after.x());
    const double l0 = before.norm(), l1 = after.norm();
    out[j].heading = j == 0 ? c0 : b == j ? c1 : c0 + l0 / (l0 + l1) * std::remainder(c1 - c0, 2.0 * M_PI);
  }
  return result;
}

}  // namespace calmride::scenarios::internal
