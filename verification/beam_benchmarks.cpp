#include "verification/beam_benchmarks.hpp"

#include <fmt/format.h>

#include <utility>

#include "verification/beam_suite.hpp"

namespace fiberdem::verification {

using beam_suite::kDensity, beam_suite::kLength, beam_suite::kPoisson, beam_suite::kRadius,
    beam_suite::kRampPeriods, beam_suite::kRtol, beam_suite::kSettleTolerance,
    beam_suite::kStaticBondDamping, beam_suite::kStaticPeriods;

namespace {

const std::vector<double> kAllModuli{1e1, 1e4, 1e7, 1e10};
const std::vector<std::string> kAllMethods{"explicit", "cvode", "ida", "arkode"};

}  // namespace

std::string beam_suite_description() {
  return fmt::format(
      "A clamped-free fiber, L = {} m, r = {} m, rho = {} kg/m^3, nu = {}, as a chain of n "
      "elements clamped at (0,0,0) along +x. For every bond modulus E_b the loads, damping and "
      "durations scale with EI = E_b pi r^4/4, rho A and omega_1 = 1.875104^2 "
      "sqrt(EI/(rho A))/L^2 so that the nondimensional problem is the same; the numerical "
      "settings are the defaults (integrator.rtol = {}, default atol, dt and safety) for every "
      "E_b and method. Static benchmarks ramp the load over {} T_1 with run.global_damping = "
      "2 zeta omega_1 (zeta = 1 unless stated) and bond_damping = {}, run to {} T_1 and are "
      "sampled every T_1/20; each has a 'settled' check (the tip moved less than {} L over the "
      "last T_1). Vibration benchmarks are undamped and start from the undeformed state with "
      "a small modal velocity.",
      kLength, kRadius, kDensity, kPoisson, kRtol, kRampPeriods, kStaticBondDamping, kStaticPeriods,
      kSettleTolerance);
}

std::vector<Benchmark> beam_benchmarks() {
  auto grid = [](std::vector<double> moduli, std::vector<std::string> methods,
                 std::vector<int> elements, std::vector<double> params) {
    return Grid{std::move(moduli), std::move(methods), std::move(elements), std::move(params)};
  };
  std::vector<Benchmark> b;
  b.push_back({"small_deflection_tip_load", beam_suite::small_deflection_tip_load,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1e-3}),
               grid({1e4, 1e10}, {"cvode", "explicit"}, {10, 20}, {1e-3})});
  b.push_back({"small_deflection_self_weight", beam_suite::small_deflection_self_weight,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1e-3}), Grid{}});
  b.push_back({"large_deflection_tip_load", beam_suite::large_deflection_tip_load,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1.0, 3.0, 10.0}),
               grid({1e1, 1e10}, {"cvode", "ida", "arkode"}, {20}, {10.0})});
  b.push_back({"end_moment_circle", beam_suite::end_moment_circle,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1.0, 1.25, 2.0}),
               grid({1e4}, {"cvode"}, {20}, {1.25, 2.0})});
  b.push_back({"bending_frequencies", beam_suite::bending_frequencies,
               grid(kAllModuli, kAllMethods, {20, 40}, {1.0, 2.0, 3.0}),
               grid({1e7}, {"explicit", "cvode"}, {20}, {1.0})});
  b.push_back({"axial_frequency", beam_suite::axial_frequency,
               grid(kAllModuli, kAllMethods, {20, 40}, {}), Grid{}});
  b.push_back({"torsional_frequency", beam_suite::torsional_frequency,
               grid(kAllModuli, kAllMethods, {20, 40}, {}), Grid{}});
  b.push_back({"euler_buckling", beam_suite::euler_buckling,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {}), grid({1e10}, {"cvode"}, {20}, {})});
  // imex too (the default for beds): its mode-1 damping and period are measured here; at its
  // contact-free step cap (100 explicit bond steps) higher modes and static large deflections
  // are not yet within the beam benchmarks' tolerances, so it is not in the other grids.
  b.push_back({"numerical_damping", beam_suite::numerical_damping,
               grid(kAllModuli, {"explicit", "cvode", "ida", "arkode", "imex"}, {20}, {}), Grid{}});
  return b;
}

}  // namespace fiberdem::verification
