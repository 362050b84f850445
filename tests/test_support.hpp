#pragma once
// Small helpers shared by the unit tests: seeded random vectors and rotations, and the
// world-frame rotation increment used to differentiate with respect to orientation.
#include <cmath>
#include <numbers>
#include <random>

#include "model/so3.hpp"

namespace fiberdem::test {

/// Uniform in [lo, hi).
inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Uniformly distributed unit vector.
inline Vec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do {
    // One draw per declarator, last component first (the order GCC gave the old one-expression
    // form): argument order is unspecified, and a scene must not depend on the compiler.
    const double z = n(rng), y = n(rng), x = n(rng);
    v = Vec3(x, y, z);
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// Random vector with components uniform in [-scale, scale).
inline Vec3 random_vec(std::mt19937& rng, double scale) {
  const double z = uniform(rng, -scale, scale), y = uniform(rng, -scale, scale),
               x = uniform(rng, -scale, scale);  // sequenced: see random_unit
  return Vec3(x, y, z);
}

/// Random rotation vector with |phi| uniform in [0, max_angle).
inline Vec3 random_rotation_vector(std::mt19937& rng, double max_angle) {
  const Vec3 axis = random_unit(rng);  // sequenced: see random_unit
  return uniform(rng, 0.0, max_angle) * axis;
}

/// Random rotation (uniform axis, angle uniform in [0, pi)).
inline Quat random_quat(std::mt19937& rng) {
  return quat_exp(random_rotation_vector(rng, std::numbers::pi));
}

/// World-frame rotation increment, q -> exp(phi) q (the integrators' turned()), normalised.
inline Quat rotate_world(const Quat& q, const Vec3& phi) {
  return unit(turned(q, phi));
}

/// Rotation angle between two orientations, rad.
inline double angle_between(const Quat& a, const Quat& b) {
  return quat_log(a * b.conjugate()).norm();
}

}  // namespace fiberdem::test
