// What bond damping means (model/fiber_builder.hpp): a Kelvin-Voigt material viscosity,
// c = tau k in every bond mode with tau = 2 beta d sqrt(rho / E_b), so every vibration mode has
// the damping ratio zeta = tau omega / 2, whatever the element count. Checked by a linearised
// eigen-analysis of the assembled fiber at 10 and 40 elements, and by the measured decay of a
// cantilever vibrating in its first bending mode under the explicit integrator.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "integrators/velocity_verlet.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kLength = 0.02, kRadius = 5e-4, kDensity = 1000.0, kModulus = 1e9;

FiberMaterial material(double beta) {
  FiberMaterial m;
  m.density = kDensity;
  m.bond_modulus = kModulus;
  m.bond_damping = beta;
  return m;
}

/// tau = 2 beta d sqrt(rho / E_b), d = 2 r (the definition under test).
double retardation_time(double beta) {
  return 2.0 * beta * 2.0 * kRadius * std::sqrt(kDensity / kModulus);
}

void add_test_fiber(DemSystem& sys, int n, FiberClamp clamp, double beta) {
  FiberGeometry g;
  g.start = Vec3::Zero();
  g.end = Vec3(kLength, 0.0, 0.0);
  g.radius = kRadius;
  g.elements = n;
  g.clamp = clamp;
  add_fiber(sys, g, material(beta));
}

/// State with generalised displacement u (x and world rotation increment per body) and
/// generalised velocity u_dot (v and w) about the rest state.
State displaced(const State& rest, const Eigen::VectorXd& u, const Eigen::VectorXd& u_dot) {
  State s = rest;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += u.segment<3>(6 * i);
    s.q[i] = test::rotate_world(s.q[i], u.segment<3>(6 * i + 3));
    s.v[i] = u_dot.segment<3>(6 * i);
    s.w[i] = u_dot.segment<3>(6 * i + 3);
  }
  return s;
}

/// Linearisation at rest: M u'' + C u' + K u = 0. K by central differences with one
/// Richardson step (the bending eigenvalues are 1e-7 of the largest, so K needs a relative
/// accuracy far below that), C by central differences (the damping forces are linear in u').
struct Linearised {
  Eigen::MatrixXd m, c, k;
};

Linearised linearise(const DemSystem& sys) {
  const State& rest = sys.initial_state();
  const auto n = static_cast<Eigen::Index>(6 * sys.body_count());
  Linearised lin{Eigen::MatrixXd::Zero(n, n), Eigen::MatrixXd(n, n), Eigen::MatrixXd(n, n)};
  const double l = sys.length_scale(), w = sys.rate_scale();
  auto generalised_force = [&](const State& s) {
    Forces f;
    sys.implicit_forces(0.0, s, f);
    Eigen::VectorXd out(n);
    for (std::size_t i = 0; i < sys.body_count(); ++i) {
      out.segment<3>(6 * i) = f.force[i];
      out.segment<3>(6 * i + 3) = f.torque[i];
    }
    return out;
  };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  auto central = [&](const Eigen::VectorXd& du, const Eigen::VectorXd& dv, double h) {
    return Eigen::VectorXd(-(generalised_force(displaced(rest, du, dv)) -
                             generalised_force(displaced(rest, -du, -dv))) /
                           (2.0 * h));
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = (j % 6 < 3 ? l : 1.0) * 1e-3;
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(n, j);
    lin.k.col(j) = (4.0 * central(h * e, zero, h) - central(2.0 * h * e, zero, 2.0 * h)) / 3.0;
    const double hv = 1e-7 * h * w;
    lin.c.col(j) = central(zero, hv * e, hv);
  }
  lin.k = 0.5 * (lin.k + lin.k.transpose()).eval();
  lin.c = 0.5 * (lin.c + lin.c.transpose()).eval();
  for (std::size_t i = 0; i < sys.body_count(); ++i) {
    const auto b = static_cast<Eigen::Index>(6 * i);
    lin.m.block<3, 3>(b, b) = sys.inertia()[i].mass * Mat3::Identity();
    lin.m.block<3, 3>(b + 3, b + 3) = world_inertia(rest.q[i], sys.inertia()[i].moments);
  }
  return lin;
}

/// First flexible (bending) mode: natural frequency, damping ratio and shape (M-normalised).
struct Mode {
  double omega = 0.0, zeta = 0.0;
  Eigen::VectorXd shape;
};

/// The lowest undamped mode with a non-zero frequency (a free fiber's six rigid-body modes are
/// skipped), and its modal damping ratio zeta = phi^T C phi / (2 omega phi^T M phi): exact when
/// C is proportional to K, and the first-order value of a lightly damped mode otherwise.
Mode first_bending_mode(const DemSystem& sys) {
  const Linearised lin = linearise(sys);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> undamped(lin.k, lin.m);
  EXPECT_EQ(undamped.info(), Eigen::Success);
  const Eigen::VectorXd w2 = undamped.eigenvalues();
  Eigen::Index first = 0;
  while (w2(first) < 1e-9 * w2.maxCoeff()) ++first;
  Mode mode;
  mode.shape = undamped.eigenvectors().col(first);
  mode.omega = std::sqrt(w2(first));
  mode.zeta =
      mode.shape.dot(lin.c * mode.shape) / (2.0 * mode.omega * mode.shape.dot(lin.m * mode.shape));
  return mode;
}

TEST(BondDamping, FirstBendingModeDampsAlikeAtAnyElementCount) {
  constexpr double kBeta = 0.3;
  const double tau = retardation_time(kBeta);
  for (const FiberClamp clamp : {FiberClamp::start, FiberClamp::none}) {
    Mode modes[2];
    const int counts[2] = {10, 40};
    for (int k = 0; k < 2; ++k) {
      DemSystem sys;
      add_test_fiber(sys, counts[k], clamp, kBeta);
      modes[k] = first_bending_mode(sys);
      std::printf(
          "%s, %2d elements: omega_1 = %.2f rad/s, zeta_1 = %.4e (tau omega_1 / 2 = %.4e)\n",
          clamp == FiberClamp::none ? "free" : "clamped", counts[k], modes[k].omega, modes[k].zeta,
          0.5 * tau * modes[k].omega);
      EXPECT_NEAR(modes[k].zeta, 0.5 * tau * modes[k].omega, 0.02 * modes[k].zeta);
    }
    EXPECT_NEAR(modes[0].zeta / modes[1].zeta, 1.0, 0.03)
        << (clamp == FiberClamp::none ? "free" : "clamped");
    // For orientation: the cantilever's zeta_1 is about 3.52 beta (r/L)^2.
    if (clamp == FiberClamp::start) {
      EXPECT_NEAR(modes[1].zeta, 3.516 * kBeta * std::pow(kRadius / kLength, 2),
                  0.1 * modes[1].zeta);
    }
  }
}

// The decay of the tip of a 10-element cantilever released from its first bending mode shape,
// integrated explicitly: log decrement over 5 periods against zeta = tau omega_1 / 2.
TEST(BondDamping, MeasuredDecayOfTheFirstBendingMode) {
  constexpr double kBeta = 1.0;
  DemSystem sys;
  add_test_fiber(sys, 10, FiberClamp::start, kBeta);
  const Mode mode = first_bending_mode(sys);
  const double amplitude = 1e-4 * kLength;
  Eigen::VectorXd u = mode.shape;
  const State rest = sys.initial_state();
  const Vec3 tip_shape = sys.fiber_tip(displaced(rest, u, Eigen::VectorXd::Zero(u.size())), 0) -
                         sys.fiber_tip(rest, 0);
  u *= amplitude / tip_shape.norm();
  const Vec3 direction = tip_shape.normalized();
  const State s0 = displaced(rest, u, Eigen::VectorXd::Zero(u.size()));

  IntegratorSettings settings;
  settings.method = "explicit";
  VelocityVerletIntegrator verlet(sys, s0, 0.0, settings);
  const double period = 2.0 * kPi / mode.omega;
  constexpr int kPerPeriod = 32, kPeriods = 5;
  std::vector<double> y;
  for (int i = 0; i <= kPerPeriod * kPeriods + 1; ++i) {
    if (i > 0) verlet.advance_to(i * period / kPerPeriod);
    y.push_back((sys.fiber_tip(verlet.state(), 0) - sys.fiber_tip(rest, 0)).dot(direction));
  }
  // Maxima by parabolic interpolation of the samples.
  std::vector<double> peaks;
  for (std::size_t i = 1; i + 1 < y.size(); ++i)
    if (y[i] > y[i - 1] && y[i] >= y[i + 1]) {
      const double a = 0.5 * (y[i - 1] + y[i + 1]) - y[i], b = 0.5 * (y[i + 1] - y[i - 1]);
      peaks.push_back(y[i] - b * b / (4.0 * a));
    }
  ASSERT_GE(peaks.size(), 4u);
  const double cycles = static_cast<double>(peaks.size() - 1);
  const double delta = std::log(peaks.front() / peaks.back()) / cycles;
  const double zeta = delta / std::sqrt(4.0 * kPi * kPi + delta * delta);
  const double expected = 0.5 * retardation_time(kBeta) * mode.omega;
  std::printf("measured zeta_1 = %.4e, tau omega_1 / 2 = %.4e (%zu peaks)\n", zeta, expected,
              peaks.size());
  EXPECT_NEAR(zeta, expected, 0.03 * expected);
}

}  // namespace
}  // namespace fiberdem
