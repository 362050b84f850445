#include "so3.hpp"

#include <cmath>

namespace fiberdem {

Quat quat_exp_large(const Vec3& phi) {
  const double angle = phi.norm();
  const Vec3 v = phi * (std::sin(0.5 * angle) / angle);
  return Quat(std::cos(0.5 * angle), v.x(), v.y(), v.z());
}

Vec3 quat_log_large(const Quat& q_in) {
  Quat q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // q and -q are the same rotation
  const double s = q.vec().norm();
  return q.vec() * (2.0 * std::atan2(s, q.w()) / s);
}

Vec3 quat_log(const Quat& q) {
  return quat_log_unit(unit(q));
}

namespace {

/// c(t) = 1 / t^2 - (1 + cos t) / (2 t sin t) = (1 - (t/2) cot(t/2)) / t^2, the coefficient of
/// [theta]x^2 in Jr^-1, from t^2. Below t = 0.3 (bending angles in every bed) by its Taylor
/// series (Bernoulli numbers) to t^12, exact to round-off (next term below 2e-20): no sin, cos
/// or square root.
double jr_inverse_coefficient(double t2) {
  if (t2 < 0.09) {
    static constexpr double a[] = {
        1.0 / 12.0,       1.0 / 720.0,           1.0 / 30240.0,         1.0 / 1209600.0,
        1.0 / 47900160.0, 5.284190138687493e-10, 1.3382536530684679e-11};
    double c = 0.0;
    for (int k = 6; k >= 0; --k) c = c * t2 + a[k];
    return c;
  }
  const double t = std::sqrt(t2);
  return 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
}

}  // namespace

Mat3 left_jacobian(const Vec3& theta) {
  // J_l = I + a [theta]x + b [theta]x^2, a = (1 - cos t) / t^2, b = (t - sin t) / t^3; below
  // t = 0.1 by their Taylor series to t^8 (next terms below 3e-19).
  const double t2 = theta.squaredNorm();
  double a, b;
  if (t2 < 1e-2) {
    a = 0.5 - t2 * (1.0 / 24 - t2 * (1.0 / 720 - t2 * (1.0 / 40320 - t2 / 3628800)));
    b = 1.0 / 6 - t2 * (1.0 / 120 - t2 * (1.0 / 5040 - t2 * (1.0 / 362880 - t2 / 39916800)));
  } else {
    const double t = std::sqrt(t2), sh = std::sin(0.5 * t);
    a = 2.0 * sh * sh / t2;  // 1 - cos t = 2 sin^2(t/2), without cancellation
    b = (t - std::sin(t)) / (t2 * t);
  }
  const Mat3 k = skew(theta);
  return Mat3::Identity() + a * k + b * k * k;
}

Mat3 right_jacobian_inverse(const Vec3& theta) {
  const Mat3 k = skew(theta);
  const double c = jr_inverse_coefficient(theta.squaredNorm());  // coefficient of skew(theta)^2
  return Mat3::Identity() + 0.5 * k + c * k * k;
}

Vec3 right_jacobian_inverse_transpose_times(const Vec3& theta, const Vec3& m) {
  const Vec3 txm = theta.cross(m);
  return m - 0.5 * txm + jr_inverse_coefficient(theta.squaredNorm()) * theta.cross(txm);
}

Mat3 right_jacobian_inverse_transpose_derivative(const Vec3& theta, const Vec3& m) {
  const double t = theta.norm(), t2 = t * t;
  // c(t) as in right_jacobian_inverse, and e = c'(t) / t. The closed form of e cancels (terms
  // ~ 2 / t^4 against e ~ 1/360) and is 2e-12 off at t = 0.3; below that a Taylor series in t^2
  // (c = (1 - (t/2) cot(t/2)) / t^2, Bernoulli numbers), truncated at 1e-15 relative.
  const double c = jr_inverse_coefficient(t2);
  double e;
  if (t < 0.3) {
    // e = sum_k 2 k a_k t^(2k - 2) for c = sum_k a_k t^(2k), k = 1 ... 6
    static constexpr double series[] = {1.0 / 360.0,          1.0 / 7560.0,
                                        1.0 / 201600.0,       1.0 / 5987520.0,
                                        5.284190138687493e-9, 1.6059043836821615e-10};
    e = 0.0;
    for (int k = 5; k >= 0; --k) e = e * t2 + series[k];
  } else {
    const double sh = std::sin(0.5 * t);  // 1 - cos t = 2 sin^2(t/2), without cancellation
    e = (-2.0 / (t2 * t) + 1.0 / (4.0 * t * sh * sh) +
         (1.0 + std::cos(t)) / (2.0 * t2 * std::sin(t))) /
        t;
  }
  const double tm = theta.dot(m);
  const Vec3 ttm = theta * tm - t2 * m;  // theta x (theta x m)
  return 0.5 * skew(m) +
         c * (theta * m.transpose() + tm * Mat3::Identity() - 2.0 * m * theta.transpose()) +
         e * ttm * theta.transpose();
}

Quat rotation_from_z(const Vec3& axis) {
  // Shortest arc q = (s/2, (z x a)/s), s = sqrt(2 (1 + a_z)), as Quat::FromTwoVectors but with
  // 1 + a_z formed without cancellation when a_z < 0 (FromTwoVectors loses up to 1e-7 rad and
  // |q| - 1 near -z).
  const Vec3 a = axis.normalized();
  const double perp2 = a.x() * a.x() + a.y() * a.y();
  const double one_plus_c = a.z() >= 0.0 ? 1.0 + a.z() : perp2 / (1.0 - a.z());
  if (!(perp2 > 0.0) && a.z() < 0.0) return Quat(0.0, 1.0, 0.0, 0.0);  // -z: half turn about x
  const double s = std::sqrt(2.0 * one_plus_c);
  return Quat(0.5 * s, -a.y() / s, a.x() / s, 0.0).normalized();
}

}  // namespace fiberdem
