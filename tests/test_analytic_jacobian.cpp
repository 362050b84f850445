// The analytic Jacobian of the rigid-body ODE (integrators/analytic_jacobian.hpp) against its
// oracle, BlockJacobian::fill (colour-compressed finite differences), on a bent, moving,
// tumbling clamped fiber with a dead load, with the rotation-vector unknowns up to 1.4 rad from
// their references and with every motion constraint; and cvode (and ida, arkode) with the analytic
// Jacobian against the same method with the finite-difference one on the shipped cantilever case.
#include "integrators/analytic_jacobian.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "forwarding_system.hpp"
#include "integrators/block_jacobian.hpp"
#include "integrators/integrator.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "model/dem_system.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

/// A clamped 5-element fiber along a tilted axis with bond damping, background damping,
/// gravity and a ramped dead load (force and moment) at an off-axis point of the tip element.
void build_fiber(DemSystem& sys) {
  FiberMaterial m;
  m.density = 1000.0;
  m.bond_modulus = 1e6;
  m.bond_damping = 0.2;
  FiberGeometry g;
  g.start = Vec3(0, 0, 0);
  g.end = Vec3(0.1, 0.05, 0.5);
  g.radius = 0.01;
  g.elements = 5;
  g.clamp = FiberClamp::start;
  add_fiber(sys, g, m);
  sys.set_gravity(Vec3(0, 0, -9.81));
  sys.set_global_damping(0.5);
  DeadLoad load;
  load.body = sys.fibers()[0].tip_body();
  load.anchor = sys.fibers()[0].tip_anchor() + Vec3(0.005, -0.004, 0.0);
  load.force = Vec3(0.3, -0.2, 0.05);
  load.moment = Vec3(0, 2e-3, 0);
  load.ramp = 1.0;
  sys.add_load(load);
}

/// The fiber bent into an arc (each joint turned by 0.3 rad about a fixed axis, joints kept
/// together), jittered, tumbling (a common spin of 30 rad/s plus random rates), moving, and
/// with |q| scaled by up to 3 % (forces must see q/|q|).
State bent_tumbling_state(const DemSystem& sys, std::mt19937& rng) {
  const FiberRecord& f = sys.fibers()[0];
  State s = sys.initial_state();
  const Vec3 bend_axis = Vec3(1, -0.3, 0.2).normalized(), spin(10.0, -25.0, 15.0);
  Vec3 joint = s.x[0] + s.q[0] * f.element_start(0);
  for (int e = 0; e < f.elements; ++e) {
    const auto i = static_cast<std::size_t>(f.first_body + e);
    s.q[i] = (quat_exp(0.3 * (e + 1) * bend_axis) * s.q[i]).normalized();
    s.x[i] = joint - s.q[i] * f.element_start(e);
    joint = s.x[i] + s.q[i] * f.element_end(e);
  }
  const double l = sys.length_scale();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 0.02 * l);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 0.05));
    s.q[i].coeffs() *= 1.0 + test::uniform(rng, -0.03, 0.03);
    s.w[i] = spin + test::random_vec(rng, 5.0);
    s.v[i] = spin.cross(s.x[i]) + test::random_vec(rng, 0.2);
  }
  return s;
}

/// Kind of an unknown within its body: 0 x, 1 theta, 2 v, 3 w.
int kind(std::size_t unknown) {
  return static_cast<int>(unknown % kBodyStride) / 3;
}

/// Compares two value arrays of the pattern: |a - ref| <= rtol |ref| + floor m, m the largest
/// |ref| of the same (row kind, column kind), so each kind of entry has its own floor. Returns
/// the number of entries compared above their floor. `uncertainty`, where given, adds to each
/// entry's floor.
int expect_values_near(const BlockJacobian& jac, const std::vector<double>& got,
                       const std::vector<double>& ref, double rtol, double floor,
                       const std::string& what, const std::vector<double>* uncertainty = nullptr) {
  const auto& colptr = jac.column_pointers();
  const auto& rows = jac.row_indices();
  double largest[4][4] = {};
  for (BlockJacobian::Index j = 0; j < jac.size(); ++j)
    for (auto k = colptr[j]; k < colptr[j + 1]; ++k) {
      double& m = largest[kind(rows[k])][kind(j)];
      m = std::max(m, std::abs(ref[k]));
    }
  int bad = 0, above = 0;
  for (BlockJacobian::Index j = 0; j < jac.size(); ++j)
    for (auto k = colptr[j]; k < colptr[j + 1]; ++k) {
      const double f =
          floor * largest[kind(rows[k])][kind(j)] + (uncertainty ? (*uncertainty)[k] : 0.0);
      above += rtol * std::abs(ref[k]) > f;
      if (!(std::abs(got[k] - ref[k]) <= rtol * std::abs(ref[k]) + f) && ++bad <= 8)
        ADD_FAILURE() << what << " (" << rows[k] << ", " << j << "): analytic " << got[k]
                      << ", finite differences " << ref[k];
    }
  EXPECT_EQ(bad, 0) << what;
  return above;
}

/// The oracle with central differences: fill() forms (f(y + h e) - f0) / h; with
/// f(y + h e) := (rhs(y + h e) - rhs(y - h e)) / 2 and f0 = 0 that is the central difference
/// with fill()'s colouring and increments. The increments are 1e-5 max(|y_j|, scale of kind).
std::vector<double> central_oracle(const BlockJacobian& jac, RigidBodyOde& ode, double t,
                                   const std::vector<double>& y, const double kind_scale[4],
                                   double factor = 1.0) {
  const std::size_t n = y.size();
  const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  std::vector<double> typical(n), zero(n, 0.0), ym(n), fm(n), values(jac.nonzeros());
  for (std::size_t j = 0; j < n; ++j)
    typical[j] = factor * 1e-5 / sqrt_eps * std::max(std::abs(y[j]), kind_scale[kind(j)]);
  jac.fill(
      [&](const double* yp, double* fp) {
        for (std::size_t j = 0; j < n; ++j) ym[j] = y[j] - (yp[j] - y[j]);
        ode.rhs(t, yp, fp, false);
        ode.rhs(t, ym.data(), fm.data(), false);
        for (std::size_t j = 0; j < n; ++j) fp[j] = 0.5 * (fp[j] - fm[j]);
      },
      y.data(), zero.data(), typical, values.data());
  return values;
}

/// Analytic against the central-difference oracle (1e-6) and against the forward-difference
/// fill the integrators use (typical = atol / rtol, rotations 1; 1e-4 above its round-off
/// floor), at time t inside the load ramp. y stands for s with every body's rotation vector
/// random, up to 1.4 rad (kRebaseAngle is pi/2), so that the J_l(theta) terms are exercised.
void check_against_oracles(DemSystem& sys, const State& s, const std::string& what) {
  RigidBodyOde ode(sys);
  const BlockJacobian jac(sys.body_count(), sys.implicit_coupling());
  const std::size_t n = ode.size();
  const double t = 0.4;
  std::vector<double> y(n), f0(n);
  std::mt19937 rng(97);
  std::vector<Vec3> theta(s.size());
  State references = s;
  for (std::size_t i = 0; i < s.size(); ++i) {
    theta[i] = test::random_rotation_vector(rng, 1.4);
    references.q[i] = turned(s.q[i], -theta[i]);
  }
  ode.pack(references, y.data());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 3; ++k) y[i * kBodyStride + 3 + k] = theta[i][k];
  State unpacked(s.size());
  ode.unpack(y.data(), unpacked);
  for (std::size_t i = 0; i < s.size(); ++i)
    ASSERT_LT(test::angle_between(unpacked.q[i], s.q[i]), 1e-14) << what;
  ode.rhs(t, y.data(), f0.data(), false);

  AnalyticJacobian analytic(ode, jac);
  std::vector<double> values(jac.nonzeros(), std::nan(""));
  ASSERT_TRUE(analytic.fill(t, y.data(), values.data()));
  for (double v : values) ASSERT_TRUE(std::isfinite(v)) << what;

  double max_v = 0.0, max_w = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    max_v = std::max(max_v, s.v[i].norm()), max_w = std::max(max_w, s.w[i].norm());
  const double kind_scale[4] = {sys.length_scale(), 1.0, max_v, max_w};
  // Each oracle's own uncertainty: the same differences at twice the increments (round-off
  // noise halved, truncation error doubled or quadrupled) differ from it by about its error;
  // twice that widens each entry's floor. Where a fiber spins fast and is bent hard, the
  // round-off noise eps |terms of f| / increment reaches 1e-6 of some entries (central) and
  // 1e-3 (forward, at the integrators' increments).
  const auto spread = [](const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> out(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) out[k] = 2.0 * std::abs(a[k] - b[k]);
    return out;
  };
  const std::vector<double> central = central_oracle(jac, ode, t, y, kind_scale);
  const std::vector<double> central_spread =
      spread(central, central_oracle(jac, ode, t, y, kind_scale, 2.0));
  const int above =
      expect_values_near(jac, values, central, 1e-6, 1e-9, what + " vs central", &central_spread);
  EXPECT_GT(above, jac.nonzeros() / 4) << what;

  IntegratorSettings settings;
  const std::vector<double> atol =
      tolerance_vector(sys.body_count(), resolve_tolerances(settings, sys));
  std::vector<double> typical(n);
  for (std::size_t i = 0; i < n; ++i) typical[i] = kind(i) == 1 ? 1.0 : atol[i] / settings.rtol;
  std::vector<double> forward(jac.nonzeros()), forward2(jac.nonzeros());
  std::vector<double> typical2(typical);
  for (double& x : typical2) x *= 2.0;
  jac.fill([&](const double* yy, double* ff) { ode.rhs(t, yy, ff, false); }, y.data(), f0.data(),
           typical, forward.data());
  jac.fill([&](const double* yy, double* ff) { ode.rhs(t, yy, ff, false); }, y.data(), f0.data(),
           typical2, forward2.data());
  const std::vector<double> forward_spread = spread(forward, forward2);
  expect_values_near(jac, values, forward, 1e-4, 1e-6, what + " vs forward", &forward_spread);
  std::printf("%s: %d of %lld entries above the floor\n", what.c_str(), above,
              static_cast<long long>(jac.nonzeros()));
}

TEST(AnalyticJacobian, MatchesFiniteDifferenceOracleOnBentTumblingFiber) {
  DemSystem sys;
  build_fiber(sys);
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 3; ++trial)
    check_against_oracles(sys, bent_tumbling_state(sys, rng), "trial " + std::to_string(trial));
}

// The projections of constrain() and RigidBodyOde: planar (force in the plane, torque and
// angular acceleration about the axis), along_axis (force along it, no rotation) and fixed.
TEST(AnalyticJacobian, MatchesOracleWithMotionConstraints) {
  DemSystem sys;
  build_fiber(sys);
  sys.set_motion(1, Motion::planar, Vec3(0.2, 1.0, -0.3));
  sys.set_motion(2, Motion::along_axis, Vec3(1.0, 0.5, 0.2));
  sys.set_motion(3, Motion::fixed);
  std::mt19937 rng(77);
  check_against_oracles(sys, bent_tumbling_state(sys, rng), "constrained");
}

// A fiber without clamp and without background damping or loads: bonds alone.
TEST(AnalyticJacobian, MatchesOracleForBondsAlone) {
  DemSystem sys;
  FiberGeometry g;
  g.end = Vec3(0.3, -0.1, 0.2);
  g.radius = 0.01;
  g.elements = 4;
  add_fiber(sys, g, {1000.0, 1e7, 0.3, 0.3});
  std::mt19937 rng(5);
  State s = sys.initial_state();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 0.01);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 0.4));
    s.v[i] = test::random_vec(rng, 0.5);
    s.w[i] = test::random_vec(rng, 20.0);
  }
  check_against_oracles(sys, s, "bonds alone");
}

/// Forwards everything to a DemSystem but its linearisation: the integrators then fall back
/// to the finite-difference Jacobian.
class WithoutLinearisation final : public test::ForwardingSystem {
 public:
  using ForwardingSystem::ForwardingSystem;
  bool implicit_linearisation(double, const State&,
                              std::vector<LinearisationBlock>&) const override {
    return false;
  }
};

// cases/cantilever.toml (20 elements, E_b = 7.9e9 Pa, ramped tip load, background damping)
// over the load ramp and 10 ms of settling: each implicit method with the analytic Jacobian
// and with finite differences reaches the same state within the integration tolerance.
class ImplicitMethods : public testing::TestWithParam<std::string> {};

TEST_P(ImplicitMethods, AnalyticAndFiniteDifferenceJacobiansAgreeOnCantilever) {
  const CaseSpec spec = read_case_file(FIBERDEM_SOURCE_DIR "/cases/cantilever.toml",
                                       {"run.duration=0.03", "integrator.method=" + GetParam()});
  BuiltModel model = build_model(spec);
  DemSystem& sys = *model.system;
  WithoutLinearisation fd_system(sys);
  struct Run {
    State state;
    SolverStats stats;
    double seconds;
  };
  auto run = [&](MechanicalSystem& system) {
    const auto start = std::chrono::steady_clock::now();
    auto integrator = make_integrator(model.integrator, system, sys.initial_state());
    integrator->advance_to(0.03);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return Run{integrator->state(), integrator->stats(), seconds};
  };
  const Run analytic = run(sys), fd = run(fd_system);
  const std::size_t tip = static_cast<std::size_t>(sys.fibers()[0].tip_body());
  const double length = 0.1, deflection = analytic.state.x[tip].y();
  std::printf(
      "cantilever, %s: tip y/L analytic %.9f, finite differences %.9f; steps %lld / %lld, "
      "Newton iterations %lld / %lld, Jacobians %lld / %lld, rhs %lld / %lld, %.3f s / %.3f s\n",
      GetParam().c_str(), deflection / length, fd.state.x[tip].y() / length,
      static_cast<long long>(analytic.stats.steps), static_cast<long long>(fd.stats.steps),
      static_cast<long long>(analytic.stats.newton_iterations),
      static_cast<long long>(fd.stats.newton_iterations),
      static_cast<long long>(analytic.stats.jacobian_evaluations),
      static_cast<long long>(fd.stats.jacobian_evaluations),
      static_cast<long long>(analytic.stats.rhs_evaluations),
      static_cast<long long>(fd.stats.rhs_evaluations), analytic.seconds, fd.seconds);
  EXPECT_LT(deflection / length, -0.1);  // loaded and bent
  // rtol = 1e-5: the two runs take different Newton iterates and steps; their difference is
  // of the order of the global error, a small multiple of rtol times the deflection.
  for (std::size_t i = 0; i < sys.body_count(); ++i) {
    EXPECT_NEAR((analytic.state.x[i] - fd.state.x[i]).norm(), 0.0, 1e-4 * std::abs(deflection))
        << i;
    EXPECT_LT(test::angle_between(analytic.state.q[i], fd.state.q[i]), 1e-4) << i;
  }
  EXPECT_GT(analytic.stats.jacobian_evaluations, 0);
  // The analytic Jacobian is exact, so Newton needs no more iterations per step.
  EXPECT_LE(static_cast<double>(analytic.stats.newton_iterations) / analytic.stats.steps,
            1.2 * static_cast<double>(fd.stats.newton_iterations) / fd.stats.steps);
}

INSTANTIATE_TEST_SUITE_P(AnalyticJacobian, ImplicitMethods,
                         testing::Values("cvode", "ida", "arkode"));

}  // namespace
}  // namespace fiberdem
