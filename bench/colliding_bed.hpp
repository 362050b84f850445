#pragma once
/// Colliding bed (issue #7's measurement): wall time per simulated millisecond of the integration
/// methods on a bed of fibers thrown into a container, at a soft and a stiff bond modulus, all in
/// one invocation, so that the ratios come from one machine state; next to them the same bed as
/// a LAMMPS bead chain (bench/lammps/README.md), when `lmp` is installed.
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
/// an idle machine the two agree; with several threads CPU time adds up over the threads). OpenMP
/// is set per run (omp_set_num_threads) to each of the thread counts asked for (default 1).
/// A method that make_integrator() does not know (std::invalid_argument) is reported as
/// "skipped: <message>" and left out; the others go on.
///
/// Printed: per run (method, threads, E_b) the wall and CPU time per simulated ms, SolverStats
/// (steps, error-test failures, RHS and Jacobian evaluations, Newton iterations (sweeps) and
/// imex's iterations summed over the fibers, imex's steps with explicit bonds, convergence
/// failures, linear set-ups), active contacts at the end, the final kinetic energy and the energy
/// balance |energy.balance| (= |E_now + dissipated - external work - E_0|, the app's column)
/// relative to the run's energy scale (SimulationResult::energy_scale) and relative to the
/// initial mechanical energy E_0 (kinetic + bond + contact at t = 0). Then a summary per E_b:
/// KE agreement (final KE - explicit's final KE) / explicit's, and method / explicit (wall time,
/// CPU time, steps, RHS evaluations); E_b = 1e10 / E_b = 1e7 per method; with several thread
/// counts, the speedup wall(first count) / wall(n); and the LAMMPS twin (LammpsRow) with
/// fiberdem / LAMMPS per run (wall s per simulated ms against LAMMPS's loop time, and CPU s
/// against loop time x LAMMPS's "% CPU use", the figure a shared machine disturbs less). Written to
/// the output dir: colliding_bed.csv (one row per run), colliding_bed_lammps.csv (one row per E_b),
/// colliding_bed.json (the bed, the rows, the ratios, the twin), and the twin's data files and logs
/// (lammps_Eb1e+07.{data,log}, ...).
///
/// Run (Release build):
///   ./fiberdem bench --filter colliding_bed
///   FIBERDEM_BENCH_DURATION=20e-3 ./fiberdem bench --filter colliding_bed
///   FIBERDEM_BENCH_METHODS=explicit,cvode FIBERDEM_BENCH_THREADS=1,2 ./fiberdem bench ...
/// FIBERDEM_BENCH_DURATION: simulated duration in s (default 2e-3); FIBERDEM_BENCH_OUTPUT_DIR:
/// where the files go (default out/bench/colliding_bed). BenchOptions::duration / output_dir,
/// when set by the command line, take precedence over the environment. The `fiberdem bench`
/// command line has only --filter today (app/main/main.cpp), hence the variables.
/// print_colliding_bed() also reads, when set (they then replace the options' values):
/// FIBERDEM_BENCH_METHODS (comma separated, default "imex,explicit,cvode"),
/// FIBERDEM_BENCH_THREADS (comma separated OpenMP thread counts, default "1"),
/// FIBERDEM_BENCH_LAMMPS (the LAMMPS executable, default "lmp" looked up on PATH; "none": no
/// twin) and FIBERDEM_BENCH_LAMMPS_INPUT (the twin's script, default the source tree's
/// bench/lammps/colliding_bed.in).
///
/// At the default 2 ms most fibers are still in free flight, all at the same speed: only those
/// that start within about 2 mm of the floor reach it (the lowest cap centre starts at
/// z = 0.71 mm; about a dozen active contacts at the end). The 20 ms
/// (FIBERDEM_BENCH_DURATION=20e-3) is the colliding regime and takes about 10x as long.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "app/case_spec.hpp"
#include "integrators/integrator.hpp"

namespace fiberdem {

struct CollidingBedOptions {
  double duration = 2e-3;  ///< simulated time per run, s
  std::string output_dir = "out/bench/colliding_bed";
  std::vector<std::string> methods{"imex", "explicit", "cvode"};
  std::vector<double> bond_moduli{1e7, 1e10};  ///< Pa
  std::vector<int> threads{1};                 ///< OpenMP thread counts, each run with each
  std::uint64_t seed = 1;
  std::string lammps = "lmp";  ///< LAMMPS executable (a name is looked up on PATH); "": no twin
  std::string lammps_input;    ///< the twin's script; "": bench/lammps/colliding_bed.in
};

/// The bed as a case for `method` at `bond_modulus` (the same fibers for every method and
/// modulus at one seed).
CaseSpec colliding_bed_case(const std::string& method, double bond_modulus, double duration,
                            std::uint64_t seed = 1);

struct CollidingBedRow {
  std::string method;
  int threads = 1;              ///< OpenMP threads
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
  double initial_energy = 0.0;       ///< J, E_0 = kinetic + bond + contact at t = 0
  double energy_balance = 0.0;       ///< energy.balance at the end / SimulationResult::energy_scale
  double energy_balance_initial = 0.0;  ///< |energy.balance| at the end / E_0
  double ke_vs_explicit = 0.0;  ///< (KE - KE_explicit) / KE_explicit, same E_b; NaN: no explicit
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

/// What run_colliding_bed() did: the rows, and the methods it skipped (make_integrator threw
/// std::invalid_argument) with the message.
struct CollidingBedRuns {
  std::vector<CollidingBedRow> rows;
  std::vector<std::pair<std::string, std::string>> skipped;  ///< method, message
};

/// Runs every method at every modulus and thread count; prints each row as it completes (and
/// "skipped: ..." lines) when `print` is set. Fills ke_vs_explicit.
CollidingBedRuns run_colliding_bed(const CollidingBedOptions& options, bool print = false);

/// The LAMMPS bead-chain twin of the bed at one bond modulus (bench/lammps/README.md): each
/// fiber of n elements (axis length L = n l) becomes n + 1 beads of the fiber's radius at the
/// element ends s_j = j l (cap centres and joints), joined by n harmonic bonds and n - 1 harmonic
/// angles at the interior beads, i.e. at fiberdem's joints.
struct BeadChainTwin {
  double bond_modulus = 0.0;          ///< E_b, Pa
  double spacing = 0.0;               ///< l_b = l, m (bond rest length)
  double bead_radius = 0.0;           ///< m
  double interior_mass = 0.0;         ///< kg: rho A l (the rod within l/2 of the bead)
  double end_mass = 0.0;              ///< kg: rho A l/2 + a half-sphere cap (2/3) pi r^3 rho
  double bond_k = 0.0;                ///< LAMMPS K of bond harmonic, J/m^2: E_b A / l_b / 2
  double angle_k = 0.0;               ///< LAMMPS K of angle harmonic, J/rad^2: E_b I / l_b / 2
  double contact_modulus = 0.0;       ///< E given to pair granular hertz/material, Pa
  double wall_modulus = 0.0;          ///< E given to fix wall/gran: E / (1 + nu), Pa
  double poisson = 0.0;               ///< nu
  double tsuji_input = 0.0;           ///< e handed to damping tsuji (gives fiberdem's alpha)
  double tangential_stiffness = 0.0;  ///< tangential mindlin k_t input: 8 G*, Pa
  double tangential_damping = 0.0;    ///< tangential mindlin x_gamma,t
  double friction = 0.0;              ///< mu
  double bond_step = 0.0;             ///< s, l_b / sqrt(E_b / rho): 2/omega_max of the axial chain
  double contact_time = 0.0;  ///< s, Hertz contact time bead-bead at the largest impact speed
  std::int64_t steps = 0;     ///< ceil(duration / min(0.8 bond_step, contact_time / 50))
  double timestep = 0.0;      ///< s, duration / steps
};

BeadChainTwin colliding_bed_twin(double bond_modulus, double duration);

/// Writes the bed of `spec` (its fibers: start, end, elements, velocity) as a LAMMPS data file
/// for atom_style hybrid sphere angle (beads, velocities, bonds, angles).
void write_lammps_data(const CaseSpec& spec, const BeadChainTwin& twin,
                       const std::filesystem::path& file);

struct LammpsRow {
  double bond_modulus = 0.0;  ///< Pa
  double timestep = 0.0;      ///< s
  std::int64_t steps = 0;
  double simulated_time = 0.0;  ///< s, steps x timestep
  double loop_time = 0.0;       ///< s, LAMMPS's "Loop time" (the run, not the set-up)
  double cpu_time = 0.0;        ///< s, loop time x LAMMPS's "% CPU use" (robust to a busy machine)
  double process_time = 0.0;    ///< s, wall time of the whole lmp process (start, read, set-up)
  double kinetic_energy = 0.0;  ///< J, translational + rotational, at the end
  double bond_energy = 0.0;     ///< J, bonds + angles, at the end
  double ke_vs_explicit = 0.0;  ///< (KE - KE_explicit) / KE_explicit at the same E_b; NaN: none
  bool failed = false;
  std::string error;
  std::string command;
  double wall_per_ms() const {
    return simulated_time > 0.0 ? loop_time / (1e3 * simulated_time) : 0.0;
  }
  double cpu_per_ms() const {
    return simulated_time > 0.0 ? cpu_time / (1e3 * simulated_time) : 0.0;
  }
};

/// Runs the twin at one modulus with `lmp` (1 process, OMP_NUM_THREADS=1), writing its data file
/// and log into `dir`.
LammpsRow run_lammps_twin(const CaseSpec& spec, double bond_modulus, double duration,
                          const std::string& lmp, const std::filesystem::path& input,
                          const std::filesystem::path& dir);

/// Runs, prints the table and ratios, writes colliding_bed.{csv,json} into options.output_dir.
/// Returns 0, 1 when a fiberdem run failed (a failed LAMMPS run is printed and written, not
/// counted), 2 for a bad environment variable.
int print_colliding_bed(const CollidingBedOptions& options);

}  // namespace fiberdem
