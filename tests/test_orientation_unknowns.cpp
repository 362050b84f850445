// The orientation unknowns of the SUNDIALS methods (integrators/rigid_body_ode.hpp): rotation
// vectors theta from a reference per body, q = exp(theta) q_ref, rebased once a body has turned
// past kRebaseAngle.
// - The layout: pack and unpack round-trip, a rebase changes no state, and theta' = J_l^-1 w
//   is the rate that turns q at the angular velocity w.
// - A torque-free asymmetric top, moments (1, 2, 3), tumbling about its stable axis for 100
//   turns under cvode, ida and arkode: q stays unit to round-off, the references are rebased
//   (once per quarter turn or so), and the motion keeps the exact solution's invariants
//   (kinetic energy and the world angular momentum).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "model/mechanical_system.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;

/// Free rigid bodies, no forces.
class FreeBodies final : public MechanicalSystem {
 public:
  FreeBodies(std::size_t n, const Vec3& moments, double rate) : rate_(rate) {
    BodyInertia b;
    b.mass = 1.0;
    b.moments = moments;
    inertia_.assign(n, b);
  }
  std::size_t body_count() const override { return inertia_.size(); }
  const std::vector<BodyInertia>& inertia() const override { return inertia_; }
  void implicit_forces(double, const State&, Forces& out) const override {
    out.reset(inertia_.size());
  }
  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override { return {}; }
  PotentialEnergies potential_energies(double, const State&) const override { return {}; }
  CriticalSteps critical_steps() const override { return {}; }
  double length_scale() const override { return 1.0; }
  double rate_scale() const override { return rate_; }

 private:
  std::vector<BodyInertia> inertia_;
  double rate_;
};

State random_state(std::size_t n, std::mt19937& rng) {
  State s(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.x[i] = test::random_vec(rng, 1.0);
    s.q[i] = test::random_quat(rng);
    s.v[i] = test::random_vec(rng, 2.0);
    s.w[i] = test::random_vec(rng, 5.0);
  }
  return s;
}

TEST(OrientationUnknowns, PackUnpackAndRebaseKeepTheState) {
  std::mt19937 rng(41);
  FreeBodies bodies(6, Vec3(1.0, 2.0, 3.0), 1.0);
  RigidBodyOde ode(bodies);
  const State s = random_state(6, rng);
  std::vector<double> y(ode.size());
  ode.pack(s, y.data());
  EXPECT_EQ(ode.max_rotation(y.data()), 0.0);
  State back(6);
  ode.unpack(y.data(), back);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(back.x[i], s.x[i]);
    EXPECT_LT(test::angle_between(back.q[i], s.q[i]), 1e-15);
    EXPECT_EQ(back.v[i], s.v[i]);
    EXPECT_EQ(back.w[i], s.w[i]);
  }
  // Turn every body by a rotation vector of up to 3 rad, then rebase: the same state, theta 0.
  for (std::size_t i = 0; i < 6; ++i) {
    const Vec3 theta = test::random_rotation_vector(rng, 3.0);
    for (int k = 0; k < 3; ++k) y[i * kBodyStride + 3 + k] = theta[k];
  }
  State turned_state(6), rebased(6);
  ode.unpack(y.data(), turned_state);
  for (std::size_t i = 0; i < 6; ++i) {
    const Vec3 theta(y[i * kBodyStride + 3], y[i * kBodyStride + 4], y[i * kBodyStride + 5]);
    EXPECT_LT(test::angle_between(turned_state.q[i], turned(s.q[i], theta)), 1e-15);
    EXPECT_NEAR(turned_state.q[i].norm(), 1.0, 1e-15);
  }
  ode.rebase(y.data());
  EXPECT_EQ(ode.max_rotation(y.data()), 0.0);
  EXPECT_EQ(ode.rebases(), 1);
  ode.unpack(y.data(), rebased);
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_LT(test::angle_between(rebased.q[i], turned_state.q[i]), 1e-15) << i;
}

// theta' from rhs() turns q at w: exp(theta + h theta') q_ref = exp(h w) exp(theta) q_ref
// + O(h^2), so the central difference of the world rotation matches w to O(h^2).
TEST(OrientationUnknowns, RotationRateTurnsTheBodyAtItsAngularVelocity) {
  std::mt19937 rng(43);
  FreeBodies bodies(8, Vec3(1.0, 2.0, 3.0), 1.0);
  RigidBodyOde ode(bodies);
  const State s = random_state(8, rng);
  std::vector<double> y(ode.size()), ydot(ode.size());
  ode.pack(s, y.data());
  for (std::size_t i = 0; i < 8; ++i) {
    const Vec3 theta = test::random_rotation_vector(rng, i == 0 ? 0.0 : 1.5);
    for (int k = 0; k < 3; ++k) y[i * kBodyStride + 3 + k] = theta[k];
  }
  ode.rhs(0.0, y.data(), ydot.data(), true);
  const double h = 1e-5;
  std::vector<double> plus(y), minus(y);
  for (std::size_t k = 0; k < y.size(); ++k) plus[k] += h * ydot[k], minus[k] -= h * ydot[k];
  State at(8), sp(8), sm(8);
  ode.unpack(y.data(), at);
  ode.unpack(plus.data(), sp);
  ode.unpack(minus.data(), sm);
  for (std::size_t i = 0; i < 8; ++i) {
    const Vec3 rate = quat_log(sp.q[i] * sm.q[i].conjugate()) / (2.0 * h);
    EXPECT_LT((rate - at.w[i]).norm(), 1e-8 * at.w[i].norm()) << i;
  }
}

struct Spin {
  double max_drift = 0.0;       ///< max | |q| - 1 | over the samples
  double energy_error = 0.0;    ///< max relative error of the kinetic energy
  double momentum_error = 0.0;  ///< max relative error of the world angular momentum
  std::int64_t rebases = 0;
  std::int64_t steps = 0;
};

Spin spin(const std::string& method, double rtol) {
  const Vec3 moments(1.0, 2.0, 3.0);
  const double turns_per_second = 1.0;
  const Vec3 w0 = 2.0 * kPi * turns_per_second * Vec3(0.1, 0.2, 1.0);  // tumbling about body z
  FreeBodies body(1, moments, w0.norm());
  State s(1);
  s.q[0] = Quat(Eigen::AngleAxisd(0.3, Vec3(1.0, 1.0, 0.0).normalized()));
  s.w[0] = s.q[0] * w0;
  IntegratorSettings settings;
  settings.method = method;
  settings.rtol = rtol;
  auto integ = make_integrator(settings, body, s);
  const auto momentum = [&](const State& st) {
    return Vec3(world_inertia(st.q[0], moments) * st.w[0]);
  };
  const Vec3 l0 = momentum(s);
  const double e0 = kinetic_energy(s, body.inertia());
  Spin d;
  const int turns = 100, samples_per_turn = 20;
  for (int k = 1; k <= turns * samples_per_turn; ++k) {
    integ->advance_to(k / (samples_per_turn * turns_per_second));
    const State& st = integ->state();
    d.max_drift = std::max(d.max_drift, std::abs(st.q[0].norm() - 1.0));
    d.energy_error =
        std::max(d.energy_error, std::abs(kinetic_energy(st, body.inertia()) / e0 - 1.0));
    d.momentum_error = std::max(d.momentum_error, (momentum(st) - l0).norm() / l0.norm());
  }
  d.rebases = integ->stats().orientation_rebases;
  d.steps = integ->stats().steps;
  return d;
}

class TorqueFreeTop : public ::testing::TestWithParam<std::string> {};

TEST_P(TorqueFreeTop, KeepsUnitQuaternionsAndInvariantsOverManyRotations) {
  for (const double rtol : {1e-4, 1e-6}) {
    const Spin d = spin(GetParam(), rtol);
    std::printf(
        "%s rtol %.0e: max | |q| - 1 | = %.3g, %lld rebases in %lld steps, energy error %.2g, "
        "momentum error %.2g\n",
        GetParam().c_str(), rtol, d.max_drift, static_cast<long long>(d.rebases),
        static_cast<long long>(d.steps), d.energy_error, d.momentum_error);
    EXPECT_LT(d.max_drift, 1e-14) << "rtol " << rtol;
    // 100 turns about an axis near body z, 2 pi (1.02) rad per turn: about 410 quarter turns.
    EXPECT_GT(d.rebases, 300) << "rtol " << rtol;
    EXPECT_LT(d.rebases, 500) << "rtol " << rtol;
    // The restarts cost at most 30 % more steps than the quaternion unknowns of the previous
    // version took (measured: ida 24,435 / 47,448 steps, arkode 6,430 / 11,665 at rtol 1e-4 /
    // 1e-6; cvode is BDF2 as ida, with ida's counts). Measured now: cvode 27,130 / 50,840, ida
    // 30,862 / 52,929, arkode 6,611 / 11,735.
    const bool loose = rtol > 1e-5;
    const double before = GetParam() == "arkode" ? (loose ? 6430 : 11665) : (loose ? 24435 : 47448);
    EXPECT_LT(static_cast<double>(d.steps), 1.3 * before) << "rtol " << rtol;
    // The bounds the quaternion unknowns were held to. Measured now (energy, momentum): cvode
    // 9.2e-4, 1.6e-2 / 4.7e-4, 1.9e-3; ida 2.0e-3, 1.4e-2 / 4.4e-4, 2.2e-3; arkode 2.3e-3,
    // 3.6e-3 / 4.2e-4, 6.8e-4 at rtol 1e-4 / 1e-6. Before: cvode 1.1e-3, 1.2e-2 / 2.7e-5,
    // 1.9e-3; ida 3.2e-4, 1.2e-2 / 1.8e-5, 2.2e-3; arkode 2.7e-3, 4.1e-3 / 4.8e-4, 7.2e-4.
    // BDF's energy error at rtol 1e-6 is 17 to 25 times what it was: it grows while |theta| is
    // large and at each restart (a rebase angle of 0.5 to pi rad, 1,250 to 200 restarts, all
    // gave 4e-4 to 1e-3). A body of a fiber bed turns far less than 90 degrees in a run.
    const double bound = loose ? 2e-2 : 4e-3;
    EXPECT_LT(d.energy_error, bound) << "rtol " << rtol;
    EXPECT_LT(d.momentum_error, bound) << "rtol " << rtol;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, TorqueFreeTop, ::testing::Values("cvode", "ida", "arkode"),
                         [](const testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace fiberdem
