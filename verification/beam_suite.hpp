#pragma once
/// Internals shared by the beam benchmark families (beam_static_benchmarks.cpp,
/// beam_vibration_benchmarks.cpp): the fiber and its parameters for one bond modulus, the base
/// case, the job list of a grid, recording a run, and convergence orders and curves.

#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include "app/case_spec.hpp"
#include "app/simulation.hpp"
#include "verification/beam_reference.hpp"
#include "verification/benchmark.hpp"

namespace fiberdem::verification::beam_suite {

namespace ref = fiberdem::reference;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The fiber (the same in every benchmark) and the settings shared by all runs.
inline constexpr double kLength = 0.1;      // m
inline constexpr double kRadius = 1e-3;     // m
inline constexpr double kDensity = 1200.0;  // kg/m^3
inline constexpr double kPoisson = 0.3;
inline constexpr double kRtol = 1e-5;
inline constexpr double kRampPeriods = 2.0;    // static load ramp, T_1
inline constexpr double kStaticPeriods = 8.0;  // static run duration, T_1
inline constexpr double kStaticBondDamping = 0.1;
inline constexpr double kSettleTolerance = 1e-6;  // tip movement over the last T_1, / L
inline constexpr double kVibrationAmplitude =
    1e-4;  // max initial speed / (L omega) (rad/s: / omega)

/// Physical parameters of the fiber for one bond modulus.
struct Beam {
  double E = 0.0, G = 0.0, EI = 0.0, GA = 0.0, rho_A = 0.0, rho_J = 0.0;
  double omega1 = 0.0, T1 = 0.0;
  explicit Beam(double E_b);
};

/// The half-sphere end cap that the fiber builder puts on the tip element, kg.
double cap_mass();

/// Tip point mass of the end cap relative to the fiber mass (the same for every E_b).
double cap_mass_ratio();

/// One fiber clamped at start from (0,0,0) to (L,0,0), undamped, no loads, default numerics.
CaseSpec base_spec(const Beam& beam, int n, const std::string& method);

/// One simulation of a benchmark: a grid point and the benchmark's parameter.
struct Job {
  double E_b = 0.0;
  std::string method;
  int n = 0;
  double param = 0.0;
};

/// Every (param, E_b, method, n) of the grid, longest runs first.
std::vector<Job> cartesian(const Grid& g, const std::vector<double>& params);

RunKey key_of(const std::string& benchmark, const std::string& label, const Job& j);

/// Records the run and its checks (a failed run adds a failed check) and prints one line.
void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double T1,
            std::vector<Check> checks);

/// "order n->2n" checks, log2(|e(n)| / |e(2n)|), for every n whose double was run.
void add_orders(Report& report, RunKey key, const std::map<int, double>& errors, double min_order,
                Criterion criterion, const std::string& suffix = "");

/// Per-run errors grouped by (param, E_b, method) into n -> error.
using ErrorTable = std::map<std::tuple<double, double, std::string>, std::map<int, double>>;
ErrorTable group_errors(const std::vector<Job>& jobs, const std::vector<double>& errors);

/// |error| against n, one series per (E_b, method), for the jobs with parameter `param`.
Curve convergence_curve(const std::string& name, const ErrorTable& table, double param);

/// Root of f in [lo, hi] by bisection; f(lo) and f(hi) must differ in sign.
template <class F>
double bisect(F f, double lo, double hi) {
  double flo = f(lo);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    const double fm = f(mid);
    if ((fm > 0.0) == (flo > 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// The benchmarks (notes in each), static: beam_static_benchmarks.cpp.
void small_deflection_tip_load(const Grid& grid, Runner& runner);
void small_deflection_self_weight(const Grid& grid, Runner& runner);
void large_deflection_tip_load(const Grid& grid, Runner& runner);
void end_moment_circle(const Grid& grid, Runner& runner);
void euler_buckling(const Grid& grid, Runner& runner);
// Free vibration: beam_vibration_benchmarks.cpp.
void bending_frequencies(const Grid& grid, Runner& runner);
void axial_frequency(const Grid& grid, Runner& runner);
void torsional_frequency(const Grid& grid, Runner& runner);
void numerical_damping(const Grid& grid, Runner& runner);

}  // namespace fiberdem::verification::beam_suite
