// Explicit velocity Verlet with bond damping: the default step (integrator.safety = 0.8 of
// DemSystem::critical_steps().min()) must be stable for every bond damping beta = 0 ... 1, and
// a user-set integrator.dt above the stable step is rejected before the run starts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "app/run_command.hpp"
#include "integrators/velocity_verlet.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kLength = 0.02, kRadius = 5e-4;
constexpr int kElements = 20;

/// The system under test, but with no critical step of its own, so that the integrator takes
/// any fixed step it is given (the bisection probes steps above the stable one).
class NoStepLimit final : public MechanicalSystem {
 public:
  explicit NoStepLimit(const DemSystem& s) : s_(s) {}
  std::size_t body_count() const override { return s_.body_count(); }
  const std::vector<BodyInertia>& inertia() const override { return s_.inertia(); }
  void implicit_forces(double t, const State& s, Forces& out) const override {
    s_.implicit_forces(t, s, out);
  }
  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override {
    return s_.implicit_coupling();
  }
  PotentialEnergies potential_energies(double t, const State& s) const override {
    return s_.potential_energies(t, s);
  }
  CriticalSteps critical_steps() const override { return {}; }
  double length_scale() const override { return s_.length_scale(); }
  double rate_scale() const override { return s_.rate_scale(); }

 private:
  const DemSystem& s_;
};

void add_test_fiber(DemSystem& sys, FiberClamp clamp, double beta) {
  FiberGeometry g;
  g.start = Vec3::Zero();
  g.end = Vec3(kLength, 0.0, 0.0);
  g.radius = kRadius;
  g.elements = kElements;
  g.clamp = clamp;
  FiberMaterial m;
  m.density = 1000.0;
  m.bond_modulus = 1e9;
  m.bond_damping = beta;
  add_fiber(sys, g, m);
}

/// Every body displaced and turned at random (all modes excited, small amplitude).
State perturbed(const DemSystem& sys) {
  std::mt19937 rng(7);
  State s = sys.initial_state();
  const double l = kLength / kElements;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 1e-4 * l);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 1e-4));
  }
  return s;
}

double energy(const MechanicalSystem& sys, const State& s) {
  return kinetic_energy(s, sys.inertia()) + sys.potential_energies(0.0, s).bond;
}

/// Runs `steps` fixed steps of h; unstable when the energy grows 1e3-fold (or a force turns
/// non-finite). A stable run only loses energy to the damping.
bool stable(const DemSystem& sys, const State& s0, double h, int steps) {
  NoStepLimit unchecked(sys);
  IntegratorSettings settings;
  settings.method = "explicit";
  settings.dt = h;
  VelocityVerletIntegrator verlet(unchecked, s0, 0.0, settings);
  const double e0 = energy(unchecked, s0);
  const int chunk = 100;
  for (int done = 0; done < steps; done += chunk) {
    try {
      verlet.advance_to((done + chunk) * h);
    } catch (const IntegrationError&) {
      return false;
    }
    const double e = energy(unchecked, verlet.state());
    if (!std::isfinite(e) || e > 1e3 * e0) return false;
  }
  return true;
}

TEST(ExplicitStability, DefaultStepIsStableForEveryBondDamping) {
  constexpr int kSteps = 2000;
  const double safety = IntegratorSettings{}.safety;
  for (const FiberClamp clamp : {FiberClamp::start, FiberClamp::none})
    for (const double beta : {0.0, 0.1, 0.3, 0.5, 1.0}) {
      SCOPED_TRACE(testing::Message() << (clamp == FiberClamp::none ? "free" : "clamped")
                                      << " fiber, beta = " << beta);
      DemSystem sys;
      add_test_fiber(sys, clamp, beta);
      const State s0 = perturbed(sys);
      const double default_step = safety * sys.critical_steps().min();
      ASSERT_TRUE(std::isfinite(default_step));
      // Bisection for the largest stable step, in units of the default step.
      double lo = 0.0, hi = 1.0;
      while (stable(sys, s0, hi * default_step, kSteps) && hi < 64.0) {
        lo = hi;
        hi *= 2.0;
      }
      for (int it = 0; it < 7; ++it) {
        const double mid = 0.5 * (lo + hi);
        (stable(sys, s0, mid * default_step, kSteps) ? lo : hi) = mid;
      }
      std::printf("%s beta = %.1f: default step %.4e s, stability threshold / default = %.3f\n",
                  clamp == FiberClamp::none ? "free   " : "clamped", beta, default_step, lo);
      EXPECT_GE(lo, 1.0);  // the default step is stable
      EXPECT_LT(lo, 8.0);  // and not needlessly small
    }
}

TEST(ExplicitStability, UserStepAboveTheStableStepIsRejected) {
  DemSystem sys;
  add_test_fiber(sys, FiberClamp::start, 0.3);
  const double critical = sys.critical_steps().min();
  IntegratorSettings settings;
  settings.method = "explicit";
  settings.dt = 1.01 * critical;
  try {
    VelocityVerletIntegrator verlet(sys, sys.initial_state(), 0.0, settings);
    FAIL() << "no invalid_argument for dt = " << *settings.dt << " > " << critical;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("integrator.dt"), std::string::npos) << what;
    char value[32], limit[32];
    std::snprintf(value, sizeof value, "%.9g", *settings.dt);
    std::snprintf(limit, sizeof limit, "%.9g", critical);
    EXPECT_NE(what.find(value), std::string::npos) << what;
    EXPECT_NE(what.find(limit), std::string::npos) << what;
  }
  settings.dt = critical;  // at the limit: accepted
  EXPECT_NO_THROW(VelocityVerletIntegrator(sys, sys.initial_state(), 0.0, settings));
}

// Through the command line: a clean error, exit code 1, and nothing written.
TEST(ExplicitStability, RunCommandRejectsAnUnstableUserStep) {
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / "fiberdem_explicit_dt_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "case.toml";
  {
    std::ofstream out(path);
    out << "[run]\nduration = 1e-2\n\n[integrator]\nmethod = \"explicit\"\ndt = 1e-3\n\n"
           "[materials.resin]\ndensity = 1000\nyoungs_modulus = 1e9\nbond_damping = 0.3\n\n"
           "[[fibers]]\nmaterial = \"resin\"\nradius = 5e-4\nstart = [0, 0, 0]\n"
           "end = [0.02, 0, 0]\nelements = 20\nclamp = \"start\"\n\n"
           "[output]\ndir = \""
        << (dir / "out").string() << "\"\n";
  }
  RunCommandOptions options;
  options.case_path = path.string();
  options.quiet = true;
  testing::internal::CaptureStderr();
  const int code = run_command(options);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("integrator.dt"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.partial"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fiberdem
