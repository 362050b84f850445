// SO(3) helpers (model/so3.hpp): exponential and logarithm, the inverse right Jacobian, and the
// rotation that carries the body z axis onto a fiber axis.
#include "model/so3.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(So3, ExpMatchesAngleAxis) {
  std::mt19937 rng(11);
  for (int i = 0; i < 200; ++i) {
    const Vec3 phi = test::random_rotation_vector(rng, kPi);
    const Quat q = quat_exp(phi);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    const Mat3 expected = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((q.toRotationMatrix() - expected).norm(), 1e-14) << phi.transpose();
  }
}

TEST(So3, UnitMatchesNormalisation) {
  // Near unit norm (the series) and far from it (the division): within round-off of q / |q| in
  // long double.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> c(-1.0, 1.0);
  for (const double e : {0.0, 3e-16, -5e-13, 9e-9, -9e-9, 2e-8, 0.3, -0.5, 40.0, -1.0}) {
    for (int i = 0; i < 50; ++i) {
      Quat q(c(rng), c(rng), c(rng), c(rng));
      // (e = -1: a norm of 1e-12)
      q.coeffs() *= (e == -1.0 ? 1e-12 : std::sqrt(1.0 + e)) / q.coeffs().norm();
      long double n2 = 0.0L;
      for (int k = 0; k < 4; ++k) n2 += static_cast<long double>(q.coeffs()[k]) * q.coeffs()[k];
      const Quat u = unit(q);
      EXPECT_NEAR(u.coeffs().norm(), 1.0, 4e-16) << "|q|^2 - 1 = " << e;
      for (int k = 0; k < 4; ++k)
        EXPECT_NEAR(u.coeffs()[k], static_cast<double>(q.coeffs()[k] / std::sqrt(n2)), 4e-16)
            << "|q|^2 - 1 = " << e;
    }
  }
}

TEST(So3, LogInvertsExp) {
  std::mt19937 rng(12);
  for (int i = 0; i < 500; ++i) {
    // |phi| < pi: log returns the short way round, so the round trip is the identity.
    const Vec3 phi = test::random_rotation_vector(rng, kPi - 1e-6);
    const Vec3 back = quat_log(quat_exp(phi));
    EXPECT_LT((back - phi).norm(), 1e-13) << phi.transpose();
    // q and -q are the same rotation.
    const Quat minus(-quat_exp(phi).coeffs());
    EXPECT_LT((quat_log(minus) - phi).norm(), 1e-13) << phi.transpose();
  }
}

TEST(So3, LogInvertsExpForTinyAndThresholdAngles) {
  std::mt19937 rng(13);
  // 1e-10: deep in the series branches; 1e-2 and neighbours: exp's switch; 2 asin(0.01) and
  // neighbours: log's (|q.vec()| = 0.01).
  const double log_switch = 2.0 * std::asin(0.01);
  for (const double angle : {1e-300, 1e-10, 3e-7, 2e-6, 1e-2 * (1.0 - 1e-9), 1e-2 * (1.0 + 1e-9),
                             log_switch * (1.0 - 1e-9), log_switch * (1.0 + 1e-9), 0.1}) {
    for (int i = 0; i < 20; ++i) {
      const Vec3 phi = angle * test::random_unit(rng);
      const Quat q = quat_exp(phi);
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
      EXPECT_LT((quat_log(q) - phi).norm(), 1e-12 * angle) << angle;
      // The vector part is phi / 2 to relative angle^2 / 24.
      EXPECT_LT((2.0 * q.vec() - phi).norm(), (1e-12 + angle * angle / 20.0) * angle) << angle;
    }
  }
  EXPECT_EQ(quat_log(Quat::Identity()), Vec3::Zero());
}

// quat_log_unit (unit inputs, the bond kinematics) is quat_log on both sides of its series
// switch, for q and -q.
TEST(So3, LogOfUnitQuaternionIsLog) {
  std::mt19937 rng(15);
  for (const double angle : {1e-8, 1e-3, 0.01999, 0.02001, 0.3, 2.0, 3.1}) {
    for (int i = 0; i < 20; ++i) {
      const Quat q = quat_exp(angle * test::random_unit(rng));
      EXPECT_LT((quat_log_unit(q) - quat_log(q)).norm(), 2e-16 * (1.0 + 10.0 * angle)) << angle;
      const Quat minus(-q.coeffs());
      EXPECT_LT((quat_log_unit(minus) - quat_log(q)).norm(), 2e-16 * (1.0 + 10.0 * angle));
    }
  }
}

TEST(So3, LogOfUnnormalisedQuaternion) {
  const Vec3 phi(0.3, -0.2, 0.5);
  const Quat q(2.5 * quat_exp(phi).coeffs());
  EXPECT_LT((quat_log(q) - phi).norm(), 1e-14);
}

// log(exp(theta) exp(eps)) = theta + Jr^-1(theta) eps + O(eps^2), checked column by column
// with central differences (error O(h^2) ~ 1e-12, far below the tolerance).
TEST(So3, RightJacobianInverseMatchesFiniteDifferences) {
  std::mt19937 rng(14);
  auto check = [](const Vec3& theta) {
    const Mat3 jinv = right_jacobian_inverse(theta);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = h * Vec3::Unit(k);
      const Vec3 plus = quat_log(quat_exp(theta) * quat_exp(e));
      const Vec3 minus = quat_log(quat_exp(theta) * quat_exp(-e));
      const Vec3 fd = (plus - minus) / (2.0 * h);
      EXPECT_LT((fd - jinv.col(k)).norm(), 1e-8 * jinv.norm())
          << "theta = " << theta.transpose() << " column " << k;
    }
  };
  for (int i = 0; i < 100; ++i) check(test::random_rotation_vector(rng, kPi - 0.05));
  // Series branch (|theta| < 0.3) and around the switch.
  for (const double angle : {0.0, 1e-8, 5e-5, 1e-3, 0.1, 0.3 * (1 - 1e-9), 0.3 * (1 + 1e-9), 0.5})
    check(angle * test::random_unit(rng));
}

// exp(theta + eps) = exp(J_l(theta) eps) exp(theta) + O(eps^2): the world rotation of a change
// of theta, checked column by column with central differences, on both sides of the series
// switch (|theta| = 0.1) and up to pi; and J_l = Jr^T = (Jr^-1)^-T.
TEST(So3, LeftJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(17);
  auto check = [](const Vec3& theta) {
    const Mat3 jl = left_jacobian(theta);
    const double h = 1e-6;
    const Quat base_inverse = quat_exp(theta).conjugate();
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = h * Vec3::Unit(k);
      const Vec3 plus = quat_log(quat_exp(theta + e) * base_inverse);
      const Vec3 minus = quat_log(quat_exp(theta - e) * base_inverse);
      const Vec3 fd = (plus - minus) / (2.0 * h);
      EXPECT_LT((fd - jl.col(k)).norm(), 1e-8)
          << "theta = " << theta.transpose() << " column " << k;
    }
    EXPECT_LT((jl * right_jacobian_inverse(theta).transpose() - Mat3::Identity()).norm(), 1e-14)
        << theta.transpose();
  };
  for (int i = 0; i < 100; ++i) check(test::random_rotation_vector(rng, kPi - 0.05));
  for (const double angle : {0.0, 1e-8, 1e-3, 0.1 * (1 - 1e-9), 0.1 * (1 + 1e-9), 1.0, 3.0})
    check(angle * test::random_unit(rng));
  // The closed form at the series switch: a = (1 - cos t)/t^2 and b = (t - sin t)/t^3 agree
  // with it to round-off on the series' side.
  const double t = 0.0999999;
  const Vec3 th = t * Vec3(1, 2, 3).normalized();
  const Mat3 k = skew(th);
  const Mat3 closed =
      Mat3::Identity() + (1 - std::cos(t)) / (t * t) * k + (t - std::sin(t)) / (t * t * t) * k * k;
  EXPECT_LT((left_jacobian(th) - closed).norm(), 1e-13);
}

// Jr^-T m without the matrix is the matrix's product.
TEST(So3, RightJacobianInverseTransposeTimes) {
  std::mt19937 rng(16);
  for (const double angle : {0.0, 1e-6, 0.05, 0.2999, 0.3001, 1.0, 3.0}) {
    const Vec3 theta = angle * test::random_unit(rng), m = test::random_vec(rng, 2.0);
    const Vec3 expected = right_jacobian_inverse(theta).transpose() * m;
    EXPECT_LT((right_jacobian_inverse_transpose_times(theta, m) - expected).norm(),
              1e-15 * (1.0 + expected.norm()))
        << angle;
  }
}

TEST(So3, RightJacobianInverseClosedFormValues) {
  // Jr^-1(0) = I; Jr^-1 theta = theta (rotation about its own axis); the series and the closed
  // form agree at the switch to 1e-15.
  EXPECT_LT((right_jacobian_inverse(Vec3::Zero()) - Mat3::Identity()).norm(), 1e-16);
  const Vec3 theta(0.7, -1.1, 0.4);
  EXPECT_LT((right_jacobian_inverse(theta) * theta - theta).norm(), 1e-14);
  // Coefficient of K^2 on either side of the switch at |theta| = 0.3 against the closed form
  // 1/t^2 - (1 + cos t) / (2 t sin t) (whose cancellation there is ~1e-15).
  const Vec3 axis = Vec3(1, 2, 3).normalized();
  for (const double t_switch : {1e-3, 0.29999, 0.30001}) {
    const Vec3 th = t_switch * axis;
    const Mat3 k2 = skew(th) * skew(th);
    const Mat3 rest = right_jacobian_inverse(th) - Mat3::Identity() - 0.5 * skew(th);
    const double closed = 1.0 / (t_switch * t_switch) -
                          (1.0 + std::cos(t_switch)) / (2.0 * t_switch * std::sin(t_switch));
    EXPECT_NEAR(rest.norm() / k2.norm(), closed, 1e-14 / (t_switch * t_switch)) << t_switch;
  }
  // Jr^-1 is the inverse of Jr(theta) = I - (1 - cos t)/t^2 K + (t - sin t)/t^3 K^2.
  const double t = theta.norm();
  const Mat3 k = skew(theta);
  const Mat3 jr =
      Mat3::Identity() - (1 - std::cos(t)) / (t * t) * k + (t - std::sin(t)) / (t * t * t) * k * k;
  EXPECT_LT((right_jacobian_inverse(theta) * jr - Mat3::Identity()).norm(), 1e-14);
}

TEST(So3, RotationFromZMapsZOntoAxis) {
  std::mt19937 rng(15);
  auto check = [](const Vec3& axis) {
    const Quat q = rotation_from_z(axis);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15) << axis.transpose();
    EXPECT_LT((q * Vec3::UnitZ() - axis.normalized()).norm(), 1e-14) << axis.transpose();
  };
  for (int i = 0; i < 200; ++i) {
    const Vec3 axis = test::random_unit(rng);  // sequenced: see test_support.hpp
    check(test::uniform(rng, 0.01, 10.0) * axis);
  }
  check(Vec3::UnitZ());
  check(-Vec3::UnitZ());
  check(-3.0 * Vec3::UnitZ());
  check(Vec3::UnitX());
  check(Vec3(0.0, -2.0, 0.0));
  // Nearly antiparallel to z: the fixed choice for -z must not cost accuracy nearby.
  for (const double tilt : {1e-4, 1e-6, 1e-7, 1e-9, 1e-13})
    for (int i = 0; i < 10; ++i) {
      const double a = test::uniform(rng, 0.0, 2.0 * kPi);
      const Vec3 side(std::cos(a), std::sin(a), 0.0);
      check(Vec3(-Vec3::UnitZ() + tilt * side));
    }
  // The choice for -z is a half turn, deterministic.
  const Quat down = rotation_from_z(-Vec3::UnitZ());
  EXPECT_NEAR(std::abs(down.w()), 0.0, 1e-15);
}

}  // namespace
}  // namespace fiberdem
