/// fiberdem command line (README, commands).
#include <CLI/CLI.hpp>
#include <iostream>

#include "analysis/waves_command.hpp"
#include "app/impact_run.hpp"
#include "app/run_command.hpp"
#include "sweep/compare_command.hpp"
#include "sweep/launcher_rank.hpp"
#include "sweep/sweep_command.hpp"
#include "verification/verify_command.hpp"
#ifdef FIBERDEM_HAVE_BENCH
#include "bench/bench_command.hpp"
#endif
#ifdef FIBERDEM_HAVE_PETSC
#include "integrators/petsc/mpi_rank_group.hpp"
#include "integrators/petsc/petsc_backend.hpp"
#endif

namespace {

/// `sweep` and `compare` read the same file and take the same options.
CLI::App* add_sweep_subcommand(CLI::App& app, const char* name, const char* what,
                               fiberdem::SweepOptions& o) {
  CLI::App* cmd = app.add_subcommand(name, what);
  cmd->add_option("file", o.file, "Sweep file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--collect", o.collect, "Only gather the table and plots from finished points");
  cmd->add_flag("--dry-run", o.dry_run, "List this rank's points, run nothing");
  cmd->add_option("-j,--jobs", o.jobs,
                  "Runs at a time on this rank (default: [sweep] jobs, else cores/threads)");
  return cmd;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef FIBERDEM_HAVE_PETSC
  fiberdem::register_petsc_linear_solver();  // initialised only if a run asks for it
#endif
  CLI::App app{"fiberdem: flexible fiber packings under impact (bonded sphero-cylinder DEM)"};
  app.require_subcommand(1);

  fiberdem::RunCommandOptions run;
  auto* run_cmd = app.add_subcommand(
      "run", "Run a TOML case; results go to [output] dir (under mpirun: one bed over the ranks)");
  run_cmd->add_option("case", run.case_path, "Case file (TOML), or a run's summary.json")
      ->required()
      ->check(CLI::ExistingFile);
  run_cmd
      ->add_option("--set", run.overrides,
                   "Override a case key, e.g. --set materials.resin.bond_modulus=1e6")
      ->take_all();
  run_cmd->add_flag("-q,--quiet", run.quiet, "No progress output");
  run_cmd
      ->add_option("--restart", run.restart,
                   "Continue from a checkpoint (checkpoint.json of a stopped, failed or finished "
                   "run of this case)")
      ->check(CLI::ExistingFile);
  run_cmd->add_flag("--dry-run", run.dry_run,
                    "Validate the case, print it resolved with memory and time estimates; run "
                    "nothing");

  fiberdem::PackCommandOptions pack;
  auto* pack_cmd = app.add_subcommand(
      "pack",
      "Pack and settle a fiber bed from the case's [packing]; writes <output.dir>/packing.json");
  pack_cmd->add_option("case", pack.case_path, "Case file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  pack_cmd->add_option("--set", pack.overrides, "Override a case key, as for run")->take_all();
  pack_cmd->add_flag("-q,--quiet", pack.quiet, "No progress output");

  fiberdem::SweepOptions sweep, compare;
  auto* sweep_cmd = add_sweep_subcommand(
      app, "sweep",
      "Run every point of a sweep file (base case x varied keys); resumes; mpirun-aware", sweep);
  auto* compare_cmd = add_sweep_subcommand(
      app, "compare",
      "Method comparison: a sweep file with [compare]; errors against a reference, cost", compare);

  fiberdem::VerifyOptions verify;
  auto* verify_cmd =
      app.add_subcommand("verify", "Run the verification benchmarks and write a report");
  verify_cmd->add_flag("--quick", verify.quick, "The quick subset (as in CI)");
  verify_cmd->add_option("--report-dir", verify.report_dir, "Where report.md and plots go");
  verify_cmd->add_option("--filter", verify.filter, "Only benchmarks whose name contains this");

  fiberdem::WavesOptions waves;
  auto* waves_cmd = app.add_subcommand(
      "waves", "Wave metrics (t_S, t_R, v_w, v_pk, alpha) of a load-cell CSV, as JSON");
  // No ExistingFile check: waves_command names a missing file in its own error.
  waves_cmd->add_option("file", waves.file, "CSV with a header line")->required();
  waves_cmd->add_option("--height", waves.height, "Plate distance H at impact, m")->required();
  waves_cmd->add_option("--time", waves.time, "Time column")->capture_default_str();
  waves_cmd->add_option("--source", waves.source, "Source force column")->capture_default_str();
  waves_cmd->add_option("--receiver", waves.receiver, "Receiver force column")
      ->capture_default_str();

#ifdef FIBERDEM_HAVE_BENCH
  fiberdem::BenchOptions bench;
  auto* bench_cmd = app.add_subcommand("bench", "Run the performance benchmarks");
  bench_cmd->add_option("--filter", bench.filter, "Only benchmarks whose name contains this");
#endif

  // A bad command line is bad input: CLI11 prints why, and the exit code is 1 (0 for --help).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 1;
  }
  // The commands report bad input (exit 1) and solver failures (exit 2) themselves; anything
  // that still escapes (a file operation after validation, an allocation) is a failure of the
  // run, exit 2, never std::terminate.
  try {
    if ((*run_cmd || *pack_cmd) && fiberdem::launcher_rank().size > 1) {
      if (*pack_cmd) {
        // Every rank would pack the whole bed into the same output directory.
        std::cerr << "fiberdem: error: pack runs on one MPI rank; start it without mpirun (a "
                     "run over ranks packs its bed on every rank alike)\n";
        return 1;
      }
#ifdef FIBERDEM_HAVE_PETSC
      // One bed over the ranks: the bond solve is shared out (integrators/rank_group.hpp).
      fiberdem::set_process_ranks(fiberdem::make_mpi_rank_group());
#else
      std::cerr << "fiberdem: error: run over MPI ranks needs the PETSc back-end (MPI comes "
                   "with it): apt-get install petsc-dev, then configure again\n";
      return 1;
#endif
    }
    if (*run_cmd) return fiberdem::run_command(run);
    if (*pack_cmd) return fiberdem::pack_command(pack);
    if (*sweep_cmd) return fiberdem::sweep_command(sweep);
    if (*compare_cmd) return fiberdem::compare_command(compare);
    if (*verify_cmd) return fiberdem::verify_command(verify);
    if (*waves_cmd) return fiberdem::waves_command(waves);
#ifdef FIBERDEM_HAVE_BENCH
    if (*bench_cmd) return fiberdem::bench_command(bench);
#endif
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 2;
  }
  return 1;
}
