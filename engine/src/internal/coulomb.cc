#include "internal/coulomb.h"

#include <algorithm>
#include <cmath>

namespace formation::internal {

Eigen::Vector2d ScaleIntoEllipse(const Eigen::Vector2d& lambda, double a1, double a2) {
  Eigen::Vector2d l(a1 > 0.0 ? lambda(0) : 0.0, a2 > 0.0 ? lambda(1) : 0.0);
  const double s = (a1 > 0.0 ? (l(0) / a1) * (l(0) / a1) : 0.0) + (a2 > 0.0 ? (l(1) / a2) * (l(1) / a2) : 0.0);
  if (s > 1.0) l /= std::sqrt(s);
  return l;
}

Eigen::Vector2d CoulombImpulse(const Eigen::Matrix2d& K, const Eigen::Vector2d& b, double a1, double a2) {
  const bool free1 = !(a1 > 0.0), free2 = !(a2 > 0.0);
  if (free1 && free2) return Eigen::Vector2d::Zero();
  if (free1 || free2) {  // friction along one direction only: a clamped 1-D row
    const int j = free1 ? 1 : 0;
    const double limit = free1 ? a2 : a1;
    Eigen::Vector2d l = Eigen::Vector2d::Zero();
    if (K(j, j) > 0.0) l(j) = std::clamp(-b(j) / K(j, j), -limit, limit);
    return l;
  }
  const double det = K(0, 0) * K(1, 1) - K(0, 1) * K(0, 1);
  if (!(det > 1e-12 * K(0, 0) * K(1, 1))) {  // not positive definite (degenerate rows): each row alone
    const Eigen::Vector2d l(K(0, 0) > 0.0 ? -b(0) / K(0, 0) : 0.0, K(1, 1) > 0.0 ? -b(1) / K(1, 1) : 0.0);
    return ScaleIntoEllipse(l, a1, a2);
  }
  // The impulse that stops the slip: -K^-1 b.
  const Eigen::Vector2d stop((K(0, 1) * b(1) - K(1, 1) * b(0)) / det, (K(0, 1) * b(0) - K(0, 0) * b(1)) / det);
  if ((stop(0) / a1) * (stop(0) / a1) + (stop(1) / a2) * (stop(1) / a2) <= 1.0) return stop;

  // On the boundary. In units of the limits (lambda = A z, A = diag(a1,
  // a2)) the ellipse is |z| <= 1 and the problem 1/2 z^T Ks z + bs^T z with
  // Ks = A K A, bs = A b; its solution z(g) = -(Ks + g I)^-1 bs for the
  // multiplier g >= 0 with |z(g)| = 1. In Ks's eigenvectors (eigenvalues
  // e_i, bs's components c_i), |z(g)|^2 = sum c_i^2 / (e_i + g)^2.
  const double p = a1 * a1 * K(0, 0), q = a1 * a2 * K(0, 1), r = a2 * a2 * K(1, 1);
  const double mean = 0.5 * (p + r), half = std::hypot(0.5 * (p - r), q);
  const double e[2] = {mean - half, mean + half};
  Eigen::Vector2d v2(1.0, 0.0);  // eigenvector of e[1]; (-v2.y, v2.x) that of e[0]
  if (half > 0.0) v2 = (p >= r ? Eigen::Vector2d(e[1] - r, q) : Eigen::Vector2d(q, e[1] - p)).normalized();
  const Eigen::Vector2d v1(-v2.y(), v2.x());
  const Eigen::Vector2d bs(a1 * b(0), a2 * b(1));
  const double c[2] = {v1.dot(bs), v2.dot(bs)};
  // Newton's method on 1/|z(g)| - 1, concave and increasing in g, from
  // below the root (|z| >= |bs| / (e_max + g) = 1 there): it climbs to the
  // root without overshooting, exactly in one step when Ks is isotropic.
  double g = std::max(0.0, std::hypot(c[0], c[1]) - e[1]);
  for (int it = 0; it < 30; ++it) {
    const double d0 = 1.0 / (e[0] + g), d1 = 1.0 / (e[1] + g);
    const double s = c[0] * c[0] * d0 * d0 + c[1] * c[1] * d1 * d1;  // |z|^2
    const double ds = c[0] * c[0] * d0 * d0 * d0 + c[1] * c[1] * d1 * d1 * d1;  // -d|z|^2/dg / 2
    const double n = std::sqrt(s);
    if (n - 1.0 <= 1e-12 || !(ds > 0.0)) break;
    g += (n - 1.0) * s / ds;  // -psi / psi' with psi = 1 / n - 1, psi' = ds / n^3
  }
  const Eigen::Vector2d z = (-(c[0] / (e[0] + g)) * v1 - (c[1] / (e[1] + g)) * v2).normalized();
  return {a1 * z(0), a2 * z(1)};
}

}  // namespace formation::internal
