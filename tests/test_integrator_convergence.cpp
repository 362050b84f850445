// Every integrator (explicit velocity Verlet, CVODE, IDA, ARKStep) on analytic problems:
// observed order of convergence (explicit), error that shrinks with rtol (SUNDIALS), bounded
// energy drift, and an energy ledger that balances.
//
// Problems, each a small MechanicalSystem defined here:
//   (i)   undamped harmonic oscillator, k/m = (2 pi)^2;
//   (ii)  damped oscillator, zeta = 0.1;
//   (iii) stiff two-body chain: wall -k1- body 1 -k2- body 2, k2 = 1e6 k1, started in the soft
//         mode (exact modal solution);
//   (iv)  torque-free axisymmetric body, moments (1, 1, 2): the body-frame angular velocity
//         precesses about body z at rate (I3 - I1)/I1 w3 (quaternion kinematics and gyroscopic
//         terms).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/velocity_verlet.hpp"
#include "model/mechanical_system.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;
const std::vector<std::string> kSundialsMethods = {"cvode", "ida", "arkode"};

/// Bodies coupled by linear springs and dashpots, the same matrices K and C acting on each
/// Cartesian component: F_i = -sum_j (K_ij x_j + C_ij v_j). No torques.
class LinearTestSystem final : public MechanicalSystem {
 public:
  LinearTestSystem(std::vector<BodyInertia> inertia, Eigen::MatrixXd k, Eigen::MatrixXd c,
                   double omega_max)
      : inertia_(std::move(inertia)), k_(std::move(k)), c_(std::move(c)), omega_max_(omega_max) {}

  std::size_t body_count() const override { return inertia_.size(); }
  const std::vector<BodyInertia>& inertia() const override { return inertia_; }

  void implicit_forces(double, const State& s, Forces& out) const override {
    const std::size_t n = body_count();
    out.reset(n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        out.force[i] -= k_(i, j) * s.x[j] + c_(i, j) * s.v[j];
        out.dissipation_power += c_(i, j) * s.v[i].dot(s.v[j]);
      }
  }

  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override {
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    for (std::size_t i = 0; i < body_count(); ++i)
      for (std::size_t j = i + 1; j < body_count(); ++j)
        if (k_(i, j) != 0.0 || c_(i, j) != 0.0) pairs.emplace_back(i, j);
    return pairs;
  }

  PotentialEnergies potential_energies(double, const State& s) const override {
    PotentialEnergies e;
    for (std::size_t i = 0; i < body_count(); ++i)
      for (std::size_t j = 0; j < body_count(); ++j) e.bond += 0.5 * k_(i, j) * s.x[i].dot(s.x[j]);
    return e;
  }

  CriticalSteps critical_steps() const override {
    CriticalSteps cs;
    cs.bond_axial = 2.0 / omega_max_;
    return cs;
  }
  double length_scale() const override { return 1.0; }
  double rate_scale() const override { return omega_max_; }

 private:
  std::vector<BodyInertia> inertia_;
  Eigen::MatrixXd k_, c_;
  double omega_max_;
};

struct Problem {
  std::string name;
  std::unique_ptr<LinearTestSystem> system;
  State initial;
  double t_end = 1.0;
  /// Error of a state at time t against the exact solution (dimensionless).
  std::function<double(const State&, double)> error;
};

BodyInertia body(double mass, Vec3 moments = Vec3::Ones()) {
  return {mass, moments};
}

const double kOmega = 2.0 * kPi;

Problem oscillator(double zeta) {
  Problem p;
  p.name = zeta > 0.0 ? "damped oscillator" : "harmonic oscillator";
  const double m = 1.5, k = kOmega * kOmega * m, c = 2.0 * zeta * kOmega * m;
  p.system =
      std::make_unique<LinearTestSystem>(std::vector{body(m)}, Eigen::MatrixXd::Constant(1, 1, k),
                                         Eigen::MatrixXd::Constant(1, 1, c), kOmega);
  p.initial = State(1);
  p.initial.x[0] = Vec3(1.0, 0.0, 0.0);
  p.error = [zeta](const State& s, double t) {
    const double wd = kOmega * std::sqrt(1.0 - zeta * zeta), decay = std::exp(-zeta * kOmega * t);
    const double x = decay * (std::cos(wd * t) + zeta * kOmega / wd * std::sin(wd * t));
    const double v = -decay * kOmega * kOmega / wd * std::sin(wd * t);
    return std::max((s.x[0] - Vec3(x, 0, 0)).norm(), (s.v[0] - Vec3(v, 0, 0)).norm() / kOmega);
  };
  return p;
}

Problem stiff_chain() {
  Problem p;
  p.name = "stiff chain";
  const double m1 = 1.0, m2 = 2.0, k1 = kOmega * kOmega, k2 = 1e6 * k1;
  Eigen::MatrixXd k(2, 2);
  k << k1 + k2, -k2, -k2, k2;
  // Modes of M^-1 K via the symmetric M^-1/2 K M^-1/2.
  const Eigen::Vector2d msqrt(std::sqrt(m1), std::sqrt(m2));
  const Eigen::MatrixXd ks =
      msqrt.cwiseInverse().asDiagonal() * k * msqrt.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ks);
  const double omega_soft = std::sqrt(eig.eigenvalues()(0)),
               omega_stiff = std::sqrt(eig.eigenvalues()(1));
  Eigen::Vector2d shape = msqrt.cwiseInverse().asDiagonal() * eig.eigenvectors().col(0);
  shape /= shape(1);  // x2 = 1; the stiff spring is stretched by only ~1e-6
  p.system = std::make_unique<LinearTestSystem>(std::vector{body(m1), body(m2)}, k,
                                                Eigen::MatrixXd::Zero(2, 2), omega_stiff);
  p.initial = State(2);
  p.initial.x[0] = Vec3(shape(0), 0, 0);
  p.initial.x[1] = Vec3(shape(1), 0, 0);
  p.error = [shape, omega_soft](const State& s, double t) {
    double e = 0.0;
    for (int i = 0; i < 2; ++i) {
      const Vec3 x(shape(i) * std::cos(omega_soft * t), 0, 0);
      const Vec3 v(-omega_soft * shape(i) * std::sin(omega_soft * t), 0, 0);
      e = std::max({e, (s.x[i] - x).norm(), (s.v[i] - v).norm() / omega_soft});
    }
    return e;
  };
  return p;
}

/// Exact torque-free motion of an axisymmetric body (I1 = I2): with L the (constant) world
/// angular momentum and lambda = (I3 - I1)/I1 Omega3,
///   q(t) = exp(t L/I1) q0 exp(-lambda t e3),  w(t) = L/I1 - lambda q(t) e3.
struct TorqueFreeExact {
  Vec3 moments, body_w0;
  Quat q0;
  Vec3 momentum() const { return q0 * Vec3(moments.cwiseProduct(body_w0)); }
  double lambda() const { return (moments.z() - moments.x()) / moments.x() * body_w0.z(); }
  Quat q(double t) const {
    return (quat_exp(t * momentum() / moments.x()) * q0 * quat_exp(-lambda() * t * Vec3::UnitZ()))
        .normalized();
  }
  Vec3 w(double t) const { return momentum() / moments.x() - lambda() * (q(t) * Vec3::UnitZ()); }
};

Problem torque_free() {
  Problem p;
  p.name = "torque-free top";
  const TorqueFreeExact exact{Vec3(1, 1, 2), Vec3(1.0, 0.5, 2.0), quat_exp(Vec3(0.3, -0.2, 0.1))};
  const double omega = exact.w(0.0).norm();
  p.system = std::make_unique<LinearTestSystem>(std::vector{body(1.0, exact.moments)},
                                                Eigen::MatrixXd::Zero(1, 1),
                                                Eigen::MatrixXd::Zero(1, 1), omega);
  p.initial = State(1);
  p.initial.q[0] = exact.q0;
  p.initial.w[0] = exact.w(0.0);
  p.t_end = 2.0;
  p.error = [exact, omega](const State& s, double t) {
    return test::angle_between(s.q[0], exact.q(t)) + (s.w[0] - exact.w(t)).norm() / omega;
  };
  return p;
}

IntegratorSettings explicit_settings(double dt) {
  IntegratorSettings s;
  s.method = "explicit";
  s.dt = dt;
  return s;
}

/// imex with the bonds implicit in every step (the Newmark scheme itself), or as a run
/// chooses by default (automatic: explicit within the bonds' stable step).
IntegratorSettings imex_settings(double dt, ImplicitBonds bonds = ImplicitBonds::always) {
  IntegratorSettings s;
  s.method = "imex";
  s.dt = dt;
  s.implicit_bonds = bonds;
  return s;
}

IntegratorSettings sundials_settings(const std::string& method, double rtol) {
  IntegratorSettings s;
  s.method = method;
  s.rtol = rtol;
  // Tight absolute tolerances (the solutions are O(1)), so rtol alone controls the error.
  s.atol_position = s.atol_orientation = s.atol_velocity = s.atol_angular_velocity = 1e-12;
  return s;
}

double run_error(const Problem& p, const IntegratorSettings& settings) {
  auto integrator = make_integrator(settings, *p.system, p.initial, 0.0);
  integrator->advance_to(p.t_end);
  EXPECT_DOUBLE_EQ(integrator->time(), p.t_end);
  return p.error(integrator->state(), p.t_end);
}

double mechanical_energy(const MechanicalSystem& sys, const State& s) {
  return kinetic_energy(s, sys.inertia()) + sys.potential_energies(0.0, s).bond;
}

TEST(TorqueFreeReference, ExactSolutionIsConsistent) {
  // The closed form satisfies the statement of the problem: body-frame w rotates about body z
  // at rate lambda, |w| and the world angular momentum stay constant, q(0) = q0.
  const TorqueFreeExact e{Vec3(1, 1, 2), Vec3(1.0, 0.5, 2.0), quat_exp(Vec3(0.3, -0.2, 0.1))};
  EXPECT_LT(test::angle_between(e.q(0.0), e.q0), 1e-15);
  EXPECT_LT((e.q0.conjugate() * e.w(0.0) - e.body_w0).norm(), 1e-14);
  for (const double t : {0.3, 1.0, 2.7}) {
    const Vec3 body_w = e.q(t).conjugate() * e.w(t);
    const Vec3 expected = quat_exp(e.lambda() * t * Vec3::UnitZ()) * e.body_w0;
    EXPECT_LT((body_w - expected).norm(), 1e-13) << t;
    EXPECT_LT((world_inertia(e.q(t), e.moments) * e.w(t) - e.momentum()).norm(), 1e-13);
    // dq/dt = 1/2 (0, w) q by central differences.
    const double h = 1e-5;
    const Eigen::Vector4d dq = (e.q(t + h).coeffs() - e.q(t - h).coeffs()) / (2 * h);
    const Quat wq = Quat(0, e.w(t).x(), e.w(t).y(), e.w(t).z()) * e.q(t);
    const double sign = e.q(t + h).coeffs().dot(e.q(t).coeffs()) > 0 ? 1.0 : -1.0;
    EXPECT_LT((sign * dq - 0.5 * wq.coeffs()).norm(), 1e-8) << t;
  }
}

// Velocity Verlet: second order on smooth problems, step dt and dt/2 at a fixed t_end.
TEST(IntegratorConvergence, ExplicitIsSecondOrder) {
  struct Case {
    Problem problem;
    double dt;
  };
  Case cases[] = {{oscillator(0.0), 2e-3},
                  {oscillator(0.1), 2e-3},
                  {torque_free(), 2e-3},
                  // below the stability limit 2/omega_stiff = 2.2e-4 s
                  {stiff_chain(), 1e-4}};
  for (Case& c : cases) {
    const double coarse = run_error(c.problem, explicit_settings(c.dt));
    const double fine = run_error(c.problem, explicit_settings(0.5 * c.dt));
    const double order = std::log2(coarse / fine);
    std::printf("[explicit] %-20s dt %.1e: error %.3e -> %.3e, order %.3f\n",
                c.problem.name.c_str(), c.dt, coarse, fine, order);
    EXPECT_GE(order, 1.9) << c.problem.name;
    EXPECT_LE(order, 2.3) << c.problem.name;
    EXPECT_LT(fine, 1e-3) << c.problem.name;
  }
}

// imex (implicit-explicit Newmark): second order at any step, the stiff chain included at a
// step 20 times its explicit stability limit, where the soft mode is still resolved.
TEST(IntegratorConvergence, ImexIsSecondOrderAtAnyStiffness) {
  struct Case {
    Problem problem;
    double dt;
  };
  Case cases[] = {{oscillator(0.0), 2e-3},
                  {oscillator(0.1), 2e-3},
                  {torque_free(), 2e-3},
                  {stiff_chain(), 4e-3}};
  for (Case& c : cases) {
    const double coarse = run_error(c.problem, imex_settings(c.dt));
    const double fine = run_error(c.problem, imex_settings(0.5 * c.dt));
    const double order = std::log2(coarse / fine);
    std::printf("[imex] %-20s dt %.1e: error %.3e -> %.3e, order %.3f\n", c.problem.name.c_str(),
                c.dt, coarse, fine, order);
    EXPECT_GE(order, 1.9) << c.problem.name;
    EXPECT_LE(order, 2.3) << c.problem.name;
    EXPECT_LT(fine, 2e-3) << c.problem.name;
  }
}

// imex with implicit_bonds = automatic: within the bonds' stable explicit step every force is
// explicit, and the step is velocity Verlet's (on these translational problems, the explicit
// method's states to round-off); above it the bonds are implicit in every step, as with
// `always`.
TEST(IntegratorConvergence, ImexTakesBondsExplicitlyWithinTheirStableStep) {
  for (auto make : {+[] { return oscillator(0.1); }, +[] { return stiff_chain(); }}) {
    const Problem p = make();
    const double limit = 0.8 * p.system->critical_steps().min();
    const double dt = 0.5 * limit;
    auto imex =
        make_integrator(imex_settings(dt, ImplicitBonds::automatic), *p.system, p.initial, 0.0);
    auto expl = make_integrator(explicit_settings(dt), *p.system, p.initial, 0.0);
    const double t_end = 400 * dt;
    imex->advance_to(t_end);
    expl->advance_to(t_end);
    EXPECT_EQ(imex->stats().explicit_bond_steps, imex->stats().steps) << p.name;
    EXPECT_EQ(imex->stats().newton_iterations, 0) << p.name;
    EXPECT_EQ(imex->stats().steps, expl->stats().steps) << p.name;
    for (std::size_t i = 0; i < p.initial.size(); ++i) {
      EXPECT_LT((imex->state().x[i] - expl->state().x[i]).norm(), 1e-12) << p.name;
      EXPECT_LT((imex->state().v[i] - expl->state().v[i]).norm(), 1e-12 / dt) << p.name;
    }
    // Above the limit: implicit in every step, the same run as `always`.
    auto automatic = make_integrator(imex_settings(4.0 * limit, ImplicitBonds::automatic),
                                     *p.system, p.initial, 0.0);
    auto always = make_integrator(imex_settings(4.0 * limit), *p.system, p.initial, 0.0);
    automatic->advance_to(100 * limit);
    always->advance_to(100 * limit);
    EXPECT_EQ(automatic->stats().explicit_bond_steps, 0) << p.name;
    for (std::size_t i = 0; i < p.initial.size(); ++i)
      EXPECT_EQ(automatic->state().x[i], always->state().x[i]) << p.name;
  }
}

// SUNDIALS methods: the global error follows rtol. From rtol 1e-4 to 1e-6 (atol 1e-12 held
// fixed) the error must fall by at least min_ratio, and stay below bound * rtol at both.
// CVODE and IDA run BDF2 (max order 2): the error goes as rtol^(2/3), 21.5x in theory; the
// measured ratios are 14-22x, so 12x (rtol^0.54) is the floor that does not flake. ARKStep's
// order-3 DIRK: rtol^(3/4) = 31.6x in theory, 70-120x measured; below 30x it has regressed
// (with the default trivial predictor its error stalled at ~1e-5 whatever rtol: 18x here).
struct RtolExpectation {
  std::string method;
  double min_ratio;  ///< error(rtol 1e-4) / error(rtol 1e-6)
  double bound;      ///< error(rtol) < bound * rtol
};
const RtolExpectation kRtolExpectations[] = {
    {"cvode", 12.0, 500.0}, {"ida", 12.0, 500.0}, {"arkode", 30.0, 30.0}};

TEST(IntegratorConvergence, SundialsErrorFollowsRtol) {
  std::vector<Problem> problems;
  problems.push_back(oscillator(0.0));
  problems.push_back(oscillator(0.1));
  problems.push_back(stiff_chain());
  problems.push_back(torque_free());
  for (const RtolExpectation& x : kRtolExpectations)
    for (const Problem& p : problems) {
      const double loose = run_error(p, sundials_settings(x.method, 1e-4));
      const double tight = run_error(p, sundials_settings(x.method, 1e-6));
      std::printf("[%-6s] %-20s error rtol 1e-4: %.3e, 1e-6: %.3e, ratio %.1f\n", x.method.c_str(),
                  p.name.c_str(), loose, tight, loose / tight);
      EXPECT_GE(loose / tight, x.min_ratio) << x.method << " " << p.name;
      EXPECT_LT(loose, x.bound * 1e-4) << x.method << " " << p.name;
      EXPECT_LT(tight, x.bound * 1e-6) << x.method << " " << p.name;
    }
}

// settings.order is the maximum BDF order of CVODE and IDA. (An observed-order test with the
// step held by max_step is not reliable for BDF: CVODE may stay at order 1 when the step is
// capped, and the observed order then jumps between 1 and 2 from one halving to the next.)
TEST(IntegratorConvergence, BdfMethodsHonourMaxOrder) {
  const Problem p = oscillator(0.1);
  for (const std::string method : {"cvode", "ida"}) {
    for (const int order : {1, 2}) {
      IntegratorSettings s = sundials_settings(method, 1e-6);
      s.order = order;
      auto integrator = make_integrator(s, *p.system, p.initial, 0.0);
      integrator->advance_to(p.t_end);
      EXPECT_EQ(integrator->stats().current_order, order) << method;
      EXPECT_LT(p.error(integrator->state(), p.t_end), order == 1 ? 1e-2 : 1e-3) << method;
    }
  }
}

// Undamped oscillator over 20 periods: the mechanical energy drifts by less than 1e-3.
TEST(IntegratorConvergence, EnergyDriftOfUndampedOscillator) {
  const Problem p = oscillator(0.0);
  std::vector<IntegratorSettings> all = {explicit_settings(1e-3), imex_settings(1e-3)};
  for (const std::string& m : kSundialsMethods) all.push_back(sundials_settings(m, 1e-6));
  const double e0 = mechanical_energy(*p.system, p.initial);
  for (const IntegratorSettings& s : all) {
    auto integrator = make_integrator(s, *p.system, p.initial, 0.0);
    double drift = 0.0;
    for (int period = 1; period <= 20; ++period) {
      integrator->advance_to(period * 1.0);
      drift =
          std::max(drift, std::abs(mechanical_energy(*p.system, integrator->state()) - e0) / e0);
    }
    std::printf("[%-8s] energy drift over 20 periods %.3e\n", s.method.c_str(), drift);
    EXPECT_LT(drift, 1e-3) << s.method;
    EXPECT_EQ(integrator->dissipated_energy(), 0.0) << s.method;
    EXPECT_EQ(integrator->external_work(), 0.0) << s.method;
  }
}

// Damped oscillator: the dissipated energy in the ledger equals the loss of mechanical energy.
TEST(IntegratorConvergence, EnergyLedgerOfDampedOscillator) {
  const Problem p = oscillator(0.1);
  std::vector<IntegratorSettings> all = {explicit_settings(1e-3), imex_settings(1e-3)};
  for (const std::string& m : kSundialsMethods) all.push_back(sundials_settings(m, 1e-6));
  const double e0 = mechanical_energy(*p.system, p.initial);
  for (const IntegratorSettings& s : all) {
    auto integrator = make_integrator(s, *p.system, p.initial, 0.0);
    integrator->advance_to(2.0);
    const double lost = e0 - mechanical_energy(*p.system, integrator->state());
    const double ledger = integrator->dissipated_energy();
    std::printf("[%-8s] energy lost %.6e, ledger %.6e, relative mismatch %.2e\n", s.method.c_str(),
                lost, ledger, std::abs(ledger - lost) / lost);
    EXPECT_GT(lost, 0.5 * e0) << s.method;  // e^(-2 zeta omega t) = 0.08: most of it is gone
    EXPECT_NEAR(ledger, lost, 1e-3 * lost) << s.method;
    EXPECT_EQ(integrator->external_work(), 0.0) << s.method;
  }
}

// Velocity Verlet on the torque-free top over 50 time units: the world angular momentum is
// exactly conserved (no torque, L is kicked by torques only) and the kinetic energy stays
// within the second-order bound.
TEST(IntegratorConvergence, ExplicitTorqueFreeInvariants) {
  const Problem p = torque_free();
  auto integrator = make_integrator(explicit_settings(1e-2), *p.system, p.initial, 0.0);
  const auto& inertia = p.system->inertia();
  const Vec3 l0 = world_inertia(p.initial.q[0], inertia[0].moments) * p.initial.w[0];
  const double e0 = kinetic_energy(p.initial, inertia);
  double drift = 0.0, l_error = 0.0;
  for (int k = 1; k <= 50; ++k) {
    integrator->advance_to(k * 1.0);
    const State& s = integrator->state();
    drift = std::max(drift, std::abs(kinetic_energy(s, inertia) - e0) / e0);
    l_error = std::max(l_error, (world_inertia(s.q[0], inertia[0].moments) * s.w[0] - l0).norm());
  }
  std::printf("[explicit] torque-free top, dt 1e-2, 50 s: energy drift %.3e, |L - L0| %.3e\n",
              drift, l_error);
  EXPECT_LT(l_error, 1e-12 * l0.norm());
  EXPECT_LT(drift, 1e-3);
}

// Without settings.dt the explicit step is safety x the smallest critical step.
TEST(IntegratorConvergence, ExplicitDefaultStepFromCriticalSteps) {
  const Problem p = stiff_chain();
  IntegratorSettings s;
  s.method = "explicit";
  auto integrator = make_integrator(s, *p.system, p.initial, 0.0);
  auto* verlet = dynamic_cast<VelocityVerletIntegrator*>(integrator.get());
  ASSERT_NE(verlet, nullptr);
  EXPECT_DOUBLE_EQ(verlet->step_size(), s.safety * p.system->critical_steps().min());
  // Stable and accurate at that step: the soft mode is resolved, the stiff one not excited.
  integrator->advance_to(p.t_end);
  EXPECT_LT(p.error(integrator->state(), p.t_end), 1e-6);
}

TEST(IntegratorConvergence, UnknownMethodIsRejected) {
  const Problem p = oscillator(0.0);
  IntegratorSettings s;
  s.method = "rk4";
  EXPECT_THROW(make_integrator(s, *p.system, p.initial, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace fiberdem
