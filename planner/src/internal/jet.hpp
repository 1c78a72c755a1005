#pragma once
// Second-order forward-mode derivatives over N local variables: a value with its
// exact gradient and Hessian. The NLP's per-segment functions are templates
// evaluated with double (values) or Jet<N> (values, gradients, Hessians), so
// one piece of code defines a quantity and all its derivatives.
#include <Eigen/Core>

#include <cmath>

namespace calmride::planner::internal {

template <int N>
struct Jet {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  double v = 0.0;
  Vec g = Vec::Zero();
  Mat h = Mat::Zero();

  Jet() = default;
  Jet(double value) : v(value) {}  // NOLINT: constants convert implicitly
  static Jet variable(double value, int index) {
    Jet j(value);
    j.g(index) = 1.0;
    return j;
  }
};

// f(a, b) from its partial derivatives at (a.v, b.v).
template <int N>
Jet<N> chain2(const Jet<N>& a, const Jet<N>& b, double f, double fa, double fb, double faa, double fab, double fbb) {
  Jet<N> r(f);
  r.g = fa * a.g + fb * b.g;
  r.h = fa * a.h + fb * b.h;
  if (faa != 0.0) r.h.noalias() += faa * a.g * a.g.transpose();
  if (fbb != 0.0) r.h.noalias() += fbb * b.g * b.g.transpose();
  if (fab != 0.0) {
    const typename Jet<N>::Mat cross = a.g * b.g.transpose();
    r.h += fab * (cross + cross.transpose());
  }
  return r;
}

// f(a) from f', f'' at a.v.
template <int N>
Jet<N> chain1(const Jet<N>& a, double f, double df, double ddf) {
  Jet<N> r(f);
  r.g = df * a.g;
  r.h = df * a.h;
  if (ddf != 0.0) r.h.noalias() += ddf * a.g * a.g.transpose();
  return r;
}

template <int N>
Jet<N> operator+(const Jet<N>& a, const Jet<N>& b) {
  Jet<N> r(a.v + b.v);
  r.g = a.g + b.g;
  r.h = a.h + b.h;
  return r;
}
template <int N>
Jet<N> operator-(const Jet<N>& a, const Jet<N>& b) {
  Jet<N> r(a.v - b.v);
  r.g = a.g - b.g;
  r.h = a.h - b.h;
  return r;
}
template <int N>
Jet<N> operator-(const Jet<N>& a) {
  Jet<N> r(-a.v);
  r.g = -a.g;
  r.h = -a.h;
  return r;
}
template <int N>
Jet<N> operator+(const Jet<N>& a, double b) {
  Jet<N> r = a;
  r.v += b;
  return r;
}
template <int N>
Jet<N> operator+(double b, const Jet<N>& a) {
  return a + b;
}
template <int N>
Jet<N> operator-(const Jet<N>& a, double b) {
  return a + (-b);
}
template <int N>
Jet<N> operator-(double b, const Jet<N>& a) {
  return (-a) + b;
}
template <int N>
Jet<N> operator*(const Jet<N>& a, double b) {
  Jet<N> r(a.v * b);
  r.g = a.g * b;
  r.h = a.h * b;
  return r;
}
template <int N>
Jet<N> operator*(double b, const Jet<N>& a) {
  return a * b;
}
template <int N>
Jet<N> operator/(const Jet<N>& a, double b) {
  return a * (1.0 / b);
}
template <int N>
Jet<N> operator*(const Jet<N>& a, const Jet<N>& b) {
  return chain2(a, b, a.v * b.v, b.v, a.v, 0.0, 1.0, 0.0);
}
template <int N>
Jet<N> operator/(const Jet<N>& a, const Jet<N>& b) {
  const double ib = 1.0 / b.v;
  return chain2(a, b, a.v * ib, ib, -a.v * ib * ib, 0.0, -ib * ib, 2.0 * a.v * ib * ib * ib);
}
template <int N>
Jet<N> sqrt(const Jet<N>& a) {
  const double s = std::sqrt(a.v);
  return chain1(a, s, 0.5 / s, -0.25 / (s * a.v));
}
template <int N>
Jet<N> exp(const Jet<N>& a) {
  const double e = std::exp(a.v);
  return chain1(a, e, e, e);
}
// atan2(y, x): d/dy = x/r^2, d/dx = -y/r^2.
template <int N>
Jet<N> atan2(const Jet<N>& y, const Jet<N>& x) {
  const double r2 = x.v * x.v + y.v * y.v, r4 = r2 * r2;
  return chain2(y, x, std::atan2(y.v, x.v), x.v / r2, -y.v / r2, -2.0 * x.v * y.v / r4, (y.v * y.v - x.v * x.v) / r4,
                2.0 * x.v * y.v / r4);
}

inline double value_of(double x) { return x; }
template <int N>
double value_of(const Jet<N>& x) {
  return x.v;
}

}  // namespace calmride::planner::internal
