/// fiberdem command line (README, commands).
#include <CLI/CLI.hpp>
#include <iostream>

#include "app/run_command.hpp"
#include "verification/verify_command.hpp"
#ifdef FIBERDEM_HAVE_BENCH
#include "bench/bench_command.hpp"
#endif

int main(int argc, char** argv) {
  CLI::App app{"fiberdem: flexible fiber packings under impact (bonded sphero-cylinder DEM)"};
  app.require_subcommand(1);

  fiberdem::RunCommandOptions run;
  auto* run_cmd = app.add_subcommand("run", "Run a TOML case; results go to [output] dir");
  run_cmd->add_option("case", run.case_path, "Case file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  run_cmd
      ->add_option("--set", run.overrides,
                   "Override a case key, e.g. --set materials.resin.bond_modulus=1e6")
      ->take_all();
  run_cmd->add_flag("-q,--quiet", run.quiet, "No progress output");

  fiberdem::VerifyOptions verify;
  auto* verify_cmd =
      app.add_subcommand("verify", "Run the verification benchmarks and write a report");
  verify_cmd->add_flag("--quick", verify.quick, "The quick subset (as in CI)");
  verify_cmd->add_option("--report-dir", verify.report_dir, "Where report.md and plots go");
  verify_cmd->add_option("--filter", verify.filter, "Only benchmarks whose name contains this");

#ifdef FIBERDEM_HAVE_BENCH
  fiberdem::BenchOptions bench;
  auto* bench_cmd = app.add_subcommand("bench", "Run the performance benchmarks");
  bench_cmd->add_option("--filter", bench.filter, "Only benchmarks whose name contains this");
#endif

  CLI11_PARSE(app, argc, argv);
  if (*run_cmd) return fiberdem::run_command(run);
  if (*verify_cmd) return fiberdem::verify_command(verify);
#ifdef FIBERDEM_HAVE_BENCH
  if (*bench_cmd) return fiberdem::bench_command(bench);
#endif
  return 1;
}
