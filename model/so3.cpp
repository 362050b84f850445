#include "so3.hpp"

#include <cmath>

namespace fiberdem {

Quat quat_exp_large(const Vec3& phi) {
  const double angle = phi.norm();
  const Vec3 v = phi * (std::sin(0.5 * angle) / angle);
  return Quat(std::cos(0.5 * angle), v.x(), v.y(), v.z());
}

Vec3 quat_log(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // q and -q are the same rotation
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-6) {
    // angle = 2 atan(s / w) = (2 / w) s (1 - s^2 / (3 w^2)) + O(s^5)
    const double w = q.w();
    return v * (2.0 / w) * (1.0 - s * s / (3.0 * w * w));
  }
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Mat3 right_jacobian_inverse(const Vec3& theta) {
  const double t = theta.norm();
  const Mat3 k = skew(theta);
  double c;  // coefficient of skew(theta)^2
  if (t < 1e-4) {
    c = 1.0 / 12.0 + t * t / 720.0;
  } else {
    c = 1.0 / (t * t) - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  }
  return Mat3::Identity() + 0.5 * k + c * k * k;
}

Mat3 right_jacobian_inverse_transpose_derivative(const Vec3& theta, const Vec3& m) {
  const double t = theta.norm(), t2 = t * t;
  // c(t) as in right_jacobian_inverse, and e = c'(t) / t. The closed form of e cancels (terms
  // ~ 2 / t^4 against e ~ 1/360) and is 2e-12 off at t = 0.3; below that a Taylor series in t^2
  // (c = (1 - (t/2) cot(t/2)) / t^2, Bernoulli numbers), truncated at 1e-15 relative.
  double c, e;
  if (t < 1e-4) {
    c = 1.0 / 12.0 + t2 / 720.0;
  } else {
    c = 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  }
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
