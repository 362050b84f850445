#pragma once
/// Colliding bed (issue #7's measurement): wall time per simulated millisecond of `cvode` (the
/// default) and `explicit` on a bed of fibers thrown into a container, at a soft and a stiff
/// bond modulus, all in one invocation, so that the ratios come from one machine state.
///
/// The bed: 300 straight fibers x 7 elements (r = 0.5 mm, element cylinder length 1.01 mm, so
/// 7.07 mm cap centre to cap centre, rho = 1200 kg/m^3), placed without overlap by random
/// sequential addition (place_random_fibers, contact_scaling.hpp; seeded, deterministic) with
/// uniform random centres and directions inside a cylinder of radius 12 mm (a [[cylinders]]
/// wall) from the floor z = 0 (a fixed [[planes]] wall) up to 60 mm; solid fraction 0.067.
/// Every element starts at v = (0, 0, -1) m/s; gravity 9.81 m/s^2 along -z. One material for
/// fibers and walls: contact E = 1e7 Pa, nu = 0.3, e = 0.5, mu = 0.3; bond_modulus E_b =
/// 1e7 Pa and 1e10 Pa; bond_damping 0 (the MaterialSpec default: no bond damping). Integrator
/// settings are the case defaults (rtol 1e-4, derived atol, contact_fraction 0.02; explicit:
/// 0.8 of the critical step). run.output_interval = the duration: one output, at the end, so
/// outputs do not shorten the steps.
///
/// Each run is the path of `fiberdem run`: a CaseSpec through build_model() and simulate().
/// The timed figure is SimulationResult::wall_time (integrator set-up, the run and the two
/// samples; not build_model(), reported separately as build_s in the files). Next to it the
/// process CPU time over simulate(), which a loaded machine disturbs less than the wall time (on
/// an idle machine the two agree). OpenMP is held at 1 thread during the runs
/// (omp_set_num_threads(1)), so numbers are comparable.
///
/// Printed: per method and E_b the wall and CPU time per simulated ms, SolverStats (steps,
/// error-test failures, RHS and Jacobian evaluations, Newton iterations and convergence failures,
/// linear set-ups), active contacts at the end, the final kinetic energy and the energy balance
/// relative to the run's energy scale; then the ratios cvode/explicit at each E_b (wall time and
/// CPU time, steps, final kinetic energy) and E_b = 1e10 / E_b = 1e7 for each method. Written to
/// the output dir: colliding_bed.csv (one row per run) and colliding_bed.json (the bed, the rows,
/// the ratios).
///
/// Run (Release build):
///   ./fiberdem bench --filter colliding_bed
///   FIBERDEM_BENCH_DURATION=20e-3 ./fiberdem bench --filter colliding_bed
/// FIBERDEM_BENCH_DURATION: simulated duration in s (default 2e-3); FIBERDEM_BENCH_OUTPUT_DIR:
/// where the files go (default out/bench/colliding_bed). BenchOptions::duration / output_dir,
/// when set by the command line, take precedence over the environment. The `fiberdem bench`
/// command line has only --filter today (app/main/main.cpp), hence the variables.
///
/// At the default 2 ms most fibers are still in free flight, all at the same speed: only those
/// that start within about 2 mm of the floor reach it (the lowest cap centre starts at
/// z = 0.71 mm; about a dozen active contacts at the end). The 20 ms
/// (FIBERDEM_BENCH_DURATION=20e-3) is the colliding regime and takes about 10x as long.

#include <cstdint>
#include <string>
#include <vector>

#include "app/case_spec.hpp"
#include "integrators/integrator.hpp"

namespace fiberdem {

struct CollidingBedOptions {
  double duration = 2e-3;  ///< simulated time per run, s
  std::string output_dir = "out/bench/colliding_bed";
  std::vector<std::string> methods{"cvode", "explicit"};
  std::vector<double> bond_moduli{1e7, 1e10};  ///< Pa
  std::uint64_t seed = 1;
};

/// The bed as a case for `method` at `bond_modulus` (the same fibers for every method and
/// modulus at one seed).
CaseSpec colliding_bed_case(const std::string& method, double bond_modulus, double duration,
                            std::uint64_t seed = 1);

struct CollidingBedRow {
  std::string method;
  double bond_modulus = 0.0;    ///< Pa
  double build_time = 0.0;      ///< s, build_model()
  double wall_time = 0.0;       ///< s, SimulationResult::wall_time
  double cpu_time = 0.0;        ///< s, process CPU time over simulate() (robust to a busy machine)
  double simulated_time = 0.0;  ///< s reached
  double explicit_step = 0.0;   ///< s (explicit only)
  SolverStats stats;
  std::int64_t active_contacts = 0;  ///< at the end
  std::int64_t list_builds = 0;      ///< Verlet-list builds over the run (incl. the first)
  double kinetic_energy = 0.0;       ///< J, at the end
  double energy_balance = 0.0;       ///< energy.balance at the end / energy scale
  bool failed = false;
  std::string error;
  /// wall s per simulated ms
  double wall_per_ms() const {
    return simulated_time > 0.0 ? wall_time / (1e3 * simulated_time) : 0.0;
  }
  /// CPU s per simulated ms
  double cpu_per_ms() const {
    return simulated_time > 0.0 ? cpu_time / (1e3 * simulated_time) : 0.0;
  }
};

/// Runs every method at every modulus (1 OpenMP thread); prints each row as it completes when
/// `print` is set.
std::vector<CollidingBedRow> run_colliding_bed(const CollidingBedOptions& options,
                                               bool print = false);

/// Runs, prints the table and ratios, writes colliding_bed.{csv,json} into options.output_dir.
/// Returns 0, or 1 when a run failed.
int print_colliding_bed(const CollidingBedOptions& options);

}  // namespace fiberdem
