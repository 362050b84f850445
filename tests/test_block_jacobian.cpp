// The colour-compressed sparse Jacobian (integrators/block_jacobian.hpp): pattern, colouring,
// and values against a dense central-difference Jacobian of the rigid-body ODE.
#include "integrators/block_jacobian.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "model/dem_system.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

/// Two fibers, one clamped (n = 5) and one free (n = 4), with bond damping, background
/// damping, gravity and a ramped dead load with a lever arm at the free tip.
void build_two_fibers(DemSystem& sys) {
  FiberMaterial m;
  m.density = 1000.0;
  m.bond_modulus = 1e6;
  m.bond_damping = 0.2;
  FiberGeometry a;
  a.start = Vec3(0, 0, 0);
  a.end = Vec3(0.1, 0.05, 0.5);
  a.radius = 0.01;
  a.elements = 5;
  a.clamp = FiberClamp::start;
  add_fiber(sys, a, m);
  FiberGeometry b = a;
  b.start = Vec3(0.3, 0, 0);
  b.end = Vec3(0.3, 0.4, 0.1);
  b.elements = 4;
  b.clamp = FiberClamp::none;
  add_fiber(sys, b, m);
  sys.set_gravity(Vec3(0, 0, -9.81));
  sys.set_global_damping(0.5);
  DeadLoad load;
  load.body = sys.fibers()[1].tip_body();
  load.anchor = sys.fibers()[1].tip_anchor();
  load.force = Vec3(0.01, -0.02, 0.005);
  load.moment = Vec3(0, 1e-4, 0);
  load.ramp = 1.0;
  sys.add_load(load);
}

State perturbed_state(const DemSystem& sys, std::mt19937& rng) {
  State s = sys.initial_state();
  const double l = sys.length_scale();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 0.05 * l);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 0.1));
    s.v[i] = test::random_vec(rng, 0.1);
    s.w[i] = test::random_vec(rng, 2.0);
  }
  return s;
}

/// Greedy colouring check: no two bodies of one colour within two hops.
void expect_distance_two_colouring(std::size_t bodies, const Pairs& coupling,
                                   const std::vector<int>& colour) {
  std::vector<std::set<std::size_t>> nb(bodies);
  for (std::size_t i = 0; i < bodies; ++i) nb[i].insert(i);
  for (const auto& [a, b] : coupling) nb[a].insert(b), nb[b].insert(a);
  for (std::size_t i = 0; i < bodies; ++i)
    for (std::size_t a : nb[i])
      for (std::size_t b : nb[i])
        if (a != b) {
          EXPECT_NE(colour[a], colour[b]) << a << " and " << b << " share " << i;
        }
}

TEST(BlockJacobian, PatternOfTwoFibers) {
  DemSystem sys;
  build_two_fibers(sys);
  const Pairs coupling = sys.implicit_coupling();
  ASSERT_EQ(coupling.size(), 4u + 3u);
  const BlockJacobian jac(sys.body_count(), coupling);
  const auto n = static_cast<BlockJacobian::Index>(kBodyStride * sys.body_count());
  EXPECT_EQ(jac.size(), n);
  EXPECT_EQ(jac.colours(), 3);
  EXPECT_EQ(jac.nonzeros(),
            kBodyStride * kBodyStride *
                static_cast<BlockJacobian::Index>(sys.body_count() + 2 * coupling.size()));

  const auto& colptr = jac.column_pointers();
  const auto& rows = jac.row_indices();
  ASSERT_EQ(colptr.size(), static_cast<std::size_t>(n + 1));
  EXPECT_EQ(colptr.front(), 0);
  EXPECT_EQ(colptr.back(), jac.nonzeros());
  ASSERT_EQ(jac.diagonal_positions().size(), static_cast<std::size_t>(n));
  for (BlockJacobian::Index j = 0; j < n; ++j) {
    const auto d = jac.diagonal_positions()[j];
    EXPECT_GE(d, colptr[j]);
    EXPECT_LT(d, colptr[j + 1]);
    EXPECT_EQ(rows[d], j);
    for (auto k = colptr[j] + 1; k < colptr[j + 1]; ++k) EXPECT_LT(rows[k - 1], rows[k]);
  }
  std::vector<BlockJacobian::Index> cp(n + 1), ri(jac.nonzeros());
  jac.write_pattern(cp.data(), ri.data());
  EXPECT_EQ(cp, colptr);
  EXPECT_EQ(ri, rows);
}

TEST(BlockJacobian, ColouringOfChains) {
  // A single body, a pair, chains of any length, and a star (a hub with four neighbours).
  EXPECT_EQ(BlockJacobian(1, {}).colours(), 1);
  EXPECT_EQ(BlockJacobian(3, {}).colours(), 1);
  EXPECT_EQ(BlockJacobian(2, {{0, 1}}).colours(), 2);
  for (std::size_t n : {3u, 4u, 7u, 50u}) {
    Pairs chain;
    for (std::size_t i = 0; i + 1 < n; ++i) chain.emplace_back(i, i + 1);
    EXPECT_EQ(BlockJacobian(n, chain).colours(), 3) << n;
  }
  EXPECT_EQ(BlockJacobian(5, {{0, 1}, {0, 2}, {0, 3}, {0, 4}}).colours(), 5);
}

// The colouring is valid if the compressed Jacobian of a chain reproduces a dense one, which
// the next test checks; here the colouring is inferred from which columns change together.
TEST(BlockJacobian, ColouringIsDistanceTwo) {
  const std::size_t bodies = 9;
  const Pairs coupling = {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {5, 6}, {6, 7}, {7, 8}, {1, 6}};
  const BlockJacobian jac(bodies, coupling);
  // Recover each body's colour by counting the rhs calls in which its unknowns are perturbed.
  std::vector<double> y(kBodyStride * bodies, 0.0), f0(kBodyStride * bodies, 0.0),
      typical(kBodyStride * bodies, 1.0);
  std::vector<double> values(jac.nonzeros());
  std::vector<std::vector<int>> perturbed_in(bodies);
  int call = 0;
  jac.fill(
      [&](const double* yy, double* ff) {
        for (std::size_t b = 0; b < bodies; ++b)
          if (yy[kBodyStride * b] != 0.0) perturbed_in[b].push_back(call);
        std::fill(ff, ff + kBodyStride * bodies, 0.0);
        ++call;
      },
      y.data(), f0.data(), typical, values.data());
  EXPECT_EQ(call, kBodyStride * jac.colours());
  std::vector<int> colour(bodies);
  for (std::size_t b = 0; b < bodies; ++b) {
    ASSERT_EQ(perturbed_in[b].size(), 1u);
    colour[b] = perturbed_in[b][0];
  }
  expect_distance_two_colouring(bodies, coupling, colour);
}

// fill() against a dense central-difference Jacobian of RigidBodyOde::rhs (implicit forces
// only), column by column. Entries outside the pattern must be exactly zero.
TEST(BlockJacobian, FillMatchesDenseFiniteDifferences) {
  DemSystem sys;
  build_two_fibers(sys);
  std::mt19937 rng(301);
  const State s = perturbed_state(sys, rng);
  RigidBodyOde ode(sys);
  const std::size_t n = ode.size();
  const double t = 0.4;  // inside the load ramp
  std::vector<double> y(n), f0(n);
  ode.pack(s, y.data());
  ode.rhs(t, y.data(), f0.data(), false);

  IntegratorSettings settings;
  const std::vector<double> atol =
      tolerance_vector(sys.body_count(), resolve_tolerances(settings, sys));
  std::vector<double> typical(n);
  // (as the integrators take them: rotations on a 1 rad scale)
  for (std::size_t i = 0; i < n; ++i)
    typical[i] = i % kBodyStride / 3 == 1 ? 1.0 : atol[i] / settings.rtol;

  const BlockJacobian jac(sys.body_count(), sys.implicit_coupling());
  std::vector<double> values(jac.nonzeros(), std::nan(""));
  const long before = ode.evaluations();
  jac.fill([&](const double* yy, double* ff) { ode.rhs(t, yy, ff, false); }, y.data(), f0.data(),
           typical, values.data());
  EXPECT_EQ(ode.evaluations() - before, kBodyStride * jac.colours());
  for (double v : values) ASSERT_TRUE(std::isfinite(v));

  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(n, n);
  const auto& colptr = jac.column_pointers();
  const auto& rows = jac.row_indices();
  for (std::size_t j = 0; j < n; ++j)
    for (auto k = colptr[j]; k < colptr[j + 1]; ++k) sparse(rows[k], j) = values[k];

  // 1. The compression is lossless: the same forward differences taken one column at a time,
  // with fill()'s increments sqrt(eps) max(|y_j|, typical_j), give the same numbers (each
  // body's rows only see its own bonds, so perturbing other bodies of a colour changes nothing).
  const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  std::vector<double> yp = y, fp(n), fm(n), inc(n);
  for (std::size_t j = 0; j < n; ++j) {
    yp[j] = y[j] + sqrt_eps * std::max(std::abs(y[j]), typical[j]);
    inc[j] = yp[j] - y[j];
    ode.rhs(t, yp.data(), fp.data(), false);
    yp[j] = y[j];
    const auto begin = colptr[j], end = colptr[j + 1];
    for (std::size_t i = 0; i < n; ++i) {
      const double fd = (fp[i] - f0[i]) / inc[j];
      const bool stored = std::binary_search(rows.begin() + begin, rows.begin() + end,
                                             static_cast<BlockJacobian::Index>(i));
      if (stored) {
        EXPECT_NEAR(sparse(i, j), fd, 1e-12 * std::abs(fd)) << "(" << i << ", " << j << ")";
      } else {
        EXPECT_EQ(fd, 0.0) << "coupling outside the pattern at (" << i << ", " << j << ")";
      }
    }
  }

  // 2. Accuracy: against a dense central-difference Jacobian (increments 1e-6 of the unknown's
  // scale, error ~1e-12 relative). A forward difference has round-off noise
  // ~ eps |f_i| / inc_j (f is a sum of bond forces much larger than its derivative times inc);
  // above that floor the entries agree to 1e-5.
  Eigen::MatrixXd dense(n, n);
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(std::abs(y[j]), typical[j]);
    yp[j] = y[j] + h;
    ode.rhs(t, yp.data(), fp.data(), false);
    yp[j] = y[j] - h;
    ode.rhs(t, yp.data(), fm.data(), false);
    yp[j] = y[j];
    for (std::size_t i = 0; i < n; ++i) dense(i, j) = (fp[i] - fm[i]) / (2 * h);
  }
  // The x' = v rows are known in closed form: a check of the reference.
  for (std::size_t b = 0; b < sys.body_count(); ++b)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(dense(kBodyStride * b + k, kBodyStride * b + 6 + k), 1.0, 1e-9);
  std::vector<double> f_scale(n);  // largest |f| of the row's body and kind (x, theta, v or w)
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = i % kBodyStride, first = i - r + 3 * (r / 3), last = first + 3;
    for (std::size_t k = first; k < last; ++k) f_scale[i] = std::max(f_scale[i], std::abs(f0[k]));
  }
  int compared = 0, significant = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double column_max = dense.col(j).cwiseAbs().maxCoeff();
    for (std::size_t i = 0; i < n; ++i) {
      const double ref = dense(i, j), got = sparse(i, j);
      const double noise = 1e-13 * f_scale[i] / inc[j] + 1e-9;  // ~450 eps |f_i| / inc_j
      significant += std::abs(ref) > 1e-6 * column_max;
      if (1e-5 * std::abs(ref) > noise) {
        EXPECT_NEAR(got, ref, 1e-5 * std::abs(ref)) << "(" << i << ", " << j << ")";
        ++compared;
      } else {
        EXPECT_NEAR(got, ref, noise) << "(" << i << ", " << j << ")";
      }
    }
  }
  std::printf("BlockJacobian: %d of %d significant entries above the noise floor\n", compared,
              significant);
  EXPECT_GT(significant, jac.nonzeros() / 3);  // the stored blocks carry real couplings
  EXPECT_GT(compared, significant / 5);
}

}  // namespace
}  // namespace fiberdem
