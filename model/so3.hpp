#pragma once
/// Rotation helpers on SO(3) used by every law and integrator.
///
/// Conventions: rotation vectors are in radians; a quaternion q maps body-frame vectors to the
/// world frame (x_world = q * x_body); world-frame angular velocity w gives dq/dt = 1/2 (0, w) q.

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

/// Exponential map: rotation vector phi (rad) -> unit quaternion.
Quat quat_exp(const Vec3& phi);

/// Logarithm: unit quaternion -> rotation vector, |theta| <= pi (the short way round).
Vec3 quat_log(const Quat& q);

/// Inverse of the right Jacobian of SO(3): log(exp(theta) exp(eps)) = theta + Jr^-1(theta) eps
/// to first order in eps. Finite for |theta| < 2 pi.
Mat3 right_jacobian_inverse(const Vec3& theta);

/// d/dtheta of Jr^-1(theta)^T m at fixed m (the change of the bending-torque map with theta).
/// Jr^-T m = m - 1/2 theta x m + c(t) theta x (theta x m), t = |theta|, so the derivative is
/// 1/2 [m]x + c (theta m^T + (theta.m) I - 2 m theta^T) + (c'(t)/t) (theta x (theta x m)) theta^T.
Mat3 right_jacobian_inverse_transpose_derivative(const Vec3& theta, const Vec3& m);

/// Rotation that maps the body z axis onto the unit vector `axis` (shortest arc; a fixed
/// choice for axis == -z), so fibers built along `axis` have their element z axes along it.
Quat rotation_from_z(const Vec3& axis);

}  // namespace fiberdem
