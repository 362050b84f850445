#pragma once
/// Rotation helpers on SO(3) used by every law and integrator.
///
/// Conventions: rotation vectors are in radians; a quaternion q maps body-frame vectors to the
/// world frame (x_world = q * x_body); world-frame angular velocity w gives dq/dt = 1/2 (0, w) q.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fiberdem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

/// Unit quaternion q / |q|. Where q is of unit norm to round-off already (|q|^2 = 1 + e,
/// |e| < 1e-8: a product of unit quaternions, as every orientation update and bond end here), by
/// the series (1 + e)^-1/2 = 1 - e/2 + O(e^2), exact to round-off there and without the square
/// root and division; else with one division (Eigen's normalized() divides each coefficient).
inline Quat unit(const Quat& q) {
  const double e = q.coeffs().squaredNorm() - 1.0;
  Quat u;
  if (std::abs(e) < 1e-8) [[likely]] {
    u.coeffs() = q.coeffs() * (1.0 - 0.5 * e);
  } else {
    u.coeffs() = q.coeffs() * (1.0 / q.coeffs().norm());
  }
  return u;
}

/// The body z axis in the world, q e_z for a unit quaternion q (the third column of its rotation
/// matrix, without the other two).
inline Vec3 body_z_axis(const Quat& q) {
  return Vec3(2.0 * (q.x() * q.z() + q.w() * q.y()), 2.0 * (q.y() * q.z() - q.w() * q.x()),
              1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y()));
}

/// quat_exp for |phi| >= 1e-2 (sin and cos).
Quat quat_exp_large(const Vec3& phi);

/// Exponential map: rotation vector phi (rad) -> unit quaternion. Below 1e-2 rad (the rotation
/// per step of every integrator here) by the Taylor series of cos(a/2) and sin(a/2)/a to a^8,
/// exact to round-off (the next terms are below 1e-24) and inline: no sin, cos or division.
inline Quat quat_exp(const Vec3& phi) {
  const double a2 = phi.squaredNorm();
  if (a2 >= 1e-4) return quat_exp_large(phi);
  constexpr double c1 = 1.0 / 8, c2 = 1.0 / 48, c3 = 1.0 / 120, c4 = 1.0 / 224;
  constexpr double s1 = 1.0 / 24, s2 = 1.0 / 80, s3 = 1.0 / 168;
  const double c = 1.0 - a2 * c1 * (1.0 - a2 * c2 * (1.0 - a2 * c3 * (1.0 - a2 * c4)));
  const double k = 0.5 * (1.0 - a2 * s1 * (1.0 - a2 * s2 * (1.0 - a2 * s3)));
  return Quat(c, k * phi.x(), k * phi.y(), k * phi.z());
}

/// The one increment of an orientation, in every integrator and linearisation here: q turned
/// by the world-frame rotation vector dtheta (rad), exp(dtheta) q. A body's state delta is 6
/// entries, (dx, dtheta): x + dx and turned(q, dtheta). Unit to round-off for a unit q (a
/// product of unit quaternions).
inline Quat turned(const Quat& q, const Vec3& dtheta) {
  return quat_exp(dtheta) * q;
}

/// Logarithm: quaternion (normalised first) -> rotation vector, |theta| <= pi (the short way
/// round).
Vec3 quat_log(const Quat& q);

/// quat_log of a unit quaternion for |sin(theta/2)| >= 1e-2 (atan2).
Vec3 quat_log_large(const Quat& q);

/// quat_log of a quaternion already of unit norm to round-off (a product of unit quaternions).
/// Below |theta| = 0.02 rad (every bond's relative rotation in a bed) by the series of
/// 2 asin(s) / s in s^2 = |q.vec()|^2 to s^8, exact to round-off (the next term is below 1e-21):
/// no square root, atan2 or division, inline.
inline Vec3 quat_log_unit(const Quat& q) {
  const double s2 = q.vec().squaredNorm();
  if (s2 >= 1e-4) return quat_log_large(q);
  const double k =
      2.0 *
      (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0 + s2 * (35.0 / 1152.0)))));
  return (q.w() < 0.0 ? -k : k) * q.vec();  // q and -q are the same rotation
}

/// Left Jacobian of SO(3), J_l(theta) = Jr(theta)^T: the world angular velocity of
/// exp(theta(t)) q_ref is J_l(theta) theta'.
Mat3 left_jacobian(const Vec3& theta);

/// Inverse of the right Jacobian of SO(3): log(exp(theta) exp(eps)) = theta + Jr^-1(theta) eps
/// to first order in eps. Finite for |theta| < 2 pi.
Mat3 right_jacobian_inverse(const Vec3& theta);

/// Jr^-1(theta)^T m = m - 1/2 theta x m + c(|theta|) theta x (theta x m), without forming the
/// matrix (the bending torque of every bond evaluation).
Vec3 right_jacobian_inverse_transpose_times(const Vec3& theta, const Vec3& m);

/// d/dtheta of Jr^-1(theta)^T m at fixed m (the change of the bending-torque map with theta).
/// Jr^-T m = m - 1/2 theta x m + c(t) theta x (theta x m), t = |theta|, so the derivative is
/// 1/2 [m]x + c (theta m^T + (theta.m) I - 2 m theta^T) + (c'(t)/t) (theta x (theta x m)) theta^T.
Mat3 right_jacobian_inverse_transpose_derivative(const Vec3& theta, const Vec3& m);

/// Rotation that maps the body z axis onto the unit vector `axis` (shortest arc; a fixed
/// choice for axis == -z), so fibers built along `axis` have their element z axes along it.
Quat rotation_from_z(const Vec3& axis);

}  // namespace fiberdem
