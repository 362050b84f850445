// WorldInertia (model/state.hpp), the world inertia tensor applied to vectors in the integrators'
// inner loops, against the matrix R diag(I) R^T and its inverse, for axisymmetric bodies (the
// fiber elements and spheres: the axis-only path) and for bodies with three different moments
// (the rotation-matrix path), at random orientations.
#include <gtest/gtest.h>

#include <random>

#include "model/state.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

void check(const Vec3& moments, std::mt19937& rng) {
  BodyInertia b;
  b.mass = 1.0;
  b.moments = moments;
  const InverseInertia inverse = inverse_inertia({b})[0];
  for (int trial = 0; trial < 50; ++trial) {
    const Quat q = test::random_quat(rng);
    const Vec3 v = test::random_vec(rng, 3.0);
    const Mat3 iw = world_inertia(q, moments);
    const WorldInertia w(q, moments, inverse);
    const Vec3 times = iw * v, solved = iw.inverse() * v;
    EXPECT_LT((w.times(v) - times).norm(), 1e-14 * times.norm()) << moments.transpose();
    EXPECT_LT((w.solve(v) - solved).norm(), 1e-13 * solved.norm()) << moments.transpose();
  }
}

TEST(WorldInertia, MatchesTheWorldTensorForSymmetricAndGeneralBodies) {
  std::mt19937 rng(53);
  check(Vec3(2.0, 2.0, 0.5), rng);  // a rod: I_x = I_y
  check(Vec3(1.0, 1.0, 1.0), rng);  // a sphere
  check(Vec3(1.0, 2.0, 3.0), rng);  // no symmetry
}

}  // namespace
}  // namespace fiberdem
