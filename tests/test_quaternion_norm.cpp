// Quaternion norm under ARKStep and IDA (issue #6, item 7): neither has CVODE's projection, so
// they renormalise q after accepted steps once | |q| - 1 | exceeds a threshold tied to the
// orientation tolerance (integrators/sundials_integrator.hpp). A torque-free asymmetric top,
// moments (1, 2, 3), tumbling about its stable axis for 100 rotations, must keep the drift below
// that threshold, and still follow the exact solution's invariants (kinetic energy and the
// world angular momentum).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/sundials_integrator.hpp"
#include "model/mechanical_system.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;

/// One free rigid body, no forces.
class FreeBody final : public MechanicalSystem {
 public:
  explicit FreeBody(const Vec3& moments, double rate) : rate_(rate) {
    BodyInertia b;
    b.mass = 1.0;
    b.moments = moments;
    inertia_.push_back(b);
  }
  std::size_t body_count() const override { return 1; }
  const std::vector<BodyInertia>& inertia() const override { return inertia_; }
  void implicit_forces(double, const State&, Forces& out) const override { out.reset(1); }
  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override { return {}; }
  PotentialEnergies potential_energies(double, const State&) const override { return {}; }
  CriticalSteps critical_steps() const override { return {}; }
  double length_scale() const override { return 1.0; }
  double rate_scale() const override { return rate_; }

 private:
  std::vector<BodyInertia> inertia_;
  double rate_;
};

struct Drift {
  double max_drift = 0.0;       ///< max | |q| - 1 | over the samples
  double energy_error = 0.0;    ///< max relative error of the kinetic energy
  double momentum_error = 0.0;  ///< max relative error of the world angular momentum
  std::int64_t renormalisations = 0;
  std::int64_t steps = 0;
};

Drift spin(const std::string& method, double rtol) {
  const Vec3 moments(1.0, 2.0, 3.0);
  const double turns_per_second = 1.0;
  const Vec3 w0 = 2.0 * kPi * turns_per_second * Vec3(0.1, 0.2, 1.0);  // tumbling about body z
  FreeBody body(moments, w0.norm());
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
  Drift d;
  const int turns = 100, samples_per_turn = 20;
  for (int k = 1; k <= turns * samples_per_turn; ++k) {
    integ->advance_to(k / (samples_per_turn * turns_per_second));
    const State& st = integ->state();
    d.max_drift = std::max(d.max_drift, std::abs(st.q[0].norm() - 1.0));
    d.energy_error =
        std::max(d.energy_error, std::abs(kinetic_energy(st, body.inertia()) / e0 - 1.0));
    d.momentum_error = std::max(d.momentum_error, (momentum(st) - l0).norm() / l0.norm());
  }
  d.renormalisations = integ->stats().quaternion_renormalisations;
  d.steps = integ->stats().steps;
  return d;
}

class QuaternionNorm : public ::testing::TestWithParam<std::string> {};

TEST_P(QuaternionNorm, StaysBelowTheThresholdOverManyRotations) {
  for (const double rtol : {1e-4, 1e-6}) {
    const Drift d = spin(GetParam(), rtol);
    const double threshold = quaternion_renormalisation_threshold(rtol, 1e-6);
    std::printf(
        "%s rtol %.0e: max | |q| - 1 | = %.3g (threshold %.3g), %lld renormalisations in "
        "%lld steps, energy error %.2g, momentum error %.2g\n",
        GetParam().c_str(), rtol, d.max_drift, threshold,
        static_cast<long long>(d.renormalisations), static_cast<long long>(d.steps), d.energy_error,
        d.momentum_error);
    EXPECT_LE(d.max_drift, threshold) << "rtol " << rtol;
    // Restarts are rare: at most one per 500 steps.
    EXPECT_LE(d.renormalisations, d.steps / 500) << "rtol " << rtol;
    // The renormalisation does not spoil the motion. Without it, the invariants' errors were
    // (energy, momentum) arkode 2.8e-3, 4.2e-3 / 4.7e-4, 7.2e-4 and ida 3.2e-4, 1.2e-2 /
    // 1.3e-5, 2.2e-3 at rtol 1e-4 / 1e-6 (cvode: 1.1e-3, 1.2e-2 / 2.7e-5, 1.9e-3).
    const double bound = rtol > 1e-5 ? 2e-2 : 4e-3;
    EXPECT_LT(d.energy_error, bound) << "rtol " << rtol;
    EXPECT_LT(d.momentum_error, bound) << "rtol " << rtol;
  }
}

// Over 100 rotations at rtol 1e-6 both drift past the threshold without renormalisation
// (arkode 3.2e-4, ida 4.0e-5, threshold 2e-5), so the renormalisation must have acted.
TEST(QuaternionNorm, ArkodeAndIdaRenormaliseCvodeProjects) {
  EXPECT_GT(spin("arkode", 1e-6).renormalisations, 0);
  EXPECT_GT(spin("ida", 1e-6).renormalisations, 0);
  EXPECT_EQ(spin("cvode", 1e-6).renormalisations, 0);
}

INSTANTIATE_TEST_SUITE_P(Methods, QuaternionNorm, ::testing::Values("arkode", "ida"),
                         [](const testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace fiberdem
