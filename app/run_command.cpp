#include "run_command.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <filesystem>
#include <iostream>
#include <optional>
#include <system_error>

#include "app/case_file.hpp"
#include "app/dry_run.hpp"
#include "app/impact_run.hpp"
#include "app/model_builder.hpp"
#include "app/output_directory.hpp"
#include "app/restart.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"
#include "app/spec_json.hpp"
#include "integrators/rank_group.hpp"

namespace fiberdem {

namespace {

/// A distributed run's ranks other than 0 compute what rank 0 does but write nothing of the
/// run's: their output goes to a private folder of the system's temporary directory, removed
/// when the run ends, with no progress lines, warnings, VTK or plots.
class PrivateOutput {
 public:
  PrivateOutput(CaseSpec& spec, RunCommandOptions& options) {
    const auto ranks = process_ranks();
    if (!ranks || ranks->rank() == 0) return;
    dir_ = std::filesystem::temp_directory_path() /
           fmt::format("fiberdem-rank{}-{}", ranks->rank(), static_cast<long>(::getpid()));
    // (made here, while this rank's errors still show: a rank that stopped without a word
    // would leave only mpirun's report of its exit code)
    std::filesystem::create_directories(dir_);
    spec.output.dir = dir_.string();
    spec.output.vtk = false;
    options.quiet = true;
    options.plots = false;
    // (rank 0 prints the same warnings and errors: every rank computes the same run)
    saved_ = std::cerr.rdbuf(nullptr);
  }
  ~PrivateOutput() {
    if (dir_.empty()) return;
    std::cerr.rdbuf(saved_);
    std::error_code ignored;
    for (const char* suffix : {"", ".partial", ".failed", ".restart"})
      std::filesystem::remove_all(dir_.string() + suffix, ignored);
  }
  PrivateOutput(const PrivateOutput&) = delete;
  PrivateOutput& operator=(const PrivateOutput&) = delete;

 private:
  std::filesystem::path dir_;
  std::streambuf* saved_ = nullptr;
};

/// A run over several ranks shares out imex's bond solve; the other methods run on one rank.
void check_ranks(const CaseSpec& spec) {
  const auto ranks = process_ranks();
  if (ranks && ranks->size() > 1 && spec.integrator.method != "imex")
    throw std::invalid_argument(fmt::format(
        "{}: integrator.method = \"{}\" runs on one MPI rank; a run over {} ranks shares out the "
        "bond solve of imex (the method for beds): set integrator.method = \"imex\", or start "
        "the run without mpirun",
        spec.source, spec.integrator.method, ranks->size()));
}

}  // namespace

int run_command(const RunCommandOptions& given) {
  if (given.dry_run) return dry_run_command(given);
  RunCommandOptions options = given;
  CaseSpec spec;
  BuiltModel model;
  std::optional<RestartSource> restart;
  try {
    spec = read_case_file(options.case_path, options.overrides);
    if (!options.restart.empty()) restart = load_restart(options.restart, spec);
    check_ranks(spec);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  const PrivateOutput private_output(spec, options);
  if (spec.impact) return impact_run(spec, options, restart ? &*restart : nullptr);
  try {
    model = build_model(spec);
    model.integrator.ranks = process_ranks();
    // Constructing the integrator once validates method and solver before any file is touched.
    make_integrator(model.integrator, *model.system, model.system->initial_state());
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }

  std::optional<OutputDirectory> out;
  std::optional<VtkWriter> vtk;
  try {
    out.emplace(spec.output.dir);
    if (spec.output.vtk) vtk.emplace(out->staging() / "vtk", model, spec);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: output.dir = \"" << spec.output.dir << "\": " << e.what()
              << '\n';
    return 1;
  }
  RunOptions run;
  run.progress = options.quiet ? nullptr : &std::cerr;
  if (vtk)
    run.on_output = [&](const State& s, double t, int frame) { vtk->write_frame(s, t, frame); };
  set_checkpoint_options(run, spec, *out, restart ? &*restart : nullptr);
  if (restart && vtk) carry_vtk_frames(*restart, *vtk, options.quiet);

  if (!options.quiet)
    std::cerr << fmt::format(
        "[fiberdem] {}: {} bodies, {} bonds, method {}, duration {:.4g} s{}\n", spec.source,
        model.system->body_count(), model.system->bonds().size(), model.integrator.method,
        spec.run.duration,
        restart ? fmt::format(", from the checkpoint at t = {:.6g} s", restart->checkpoint.time)
                : std::string());
  int code = 0;
  const std::optional<SimulationResult> simulated =
      simulate_guarded(spec, model, run, restart.has_value(), code);
  if (!simulated) return code;
  const SimulationResult& result = *simulated;
  code = finish_run(*out, result, options, [&](const auto& staging) {
    write_timeseries_csv(staging / "timeseries.csv", result);
    write_summary_json(staging / "summary.json", spec, *model.system, result);
    if (vtk) vtk->finish();
  });
  if (code == 0 && !options.quiet)
    std::cerr << fmt::format("[fiberdem] done in {:.2f} s wall, {} steps; results in {}/\n",
                             result.wall_time, result.stats.steps, out->final_path().string());
  return code;
}

}  // namespace fiberdem
