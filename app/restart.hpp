#pragma once
/// The two ends of every run command (`fiberdem run`, impact runs included): starting from a
/// checkpoint (--restart), and leaving the results, the checkpoint and the exit code.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "app/case_spec.hpp"
#include "app/checkpoint.hpp"
#include "app/output_directory.hpp"
#include "app/run_command.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"

namespace fiberdem {

struct RestartSource {
  RunCheckpoint checkpoint;
  std::filesystem::path file;    ///< where it was read
  std::filesystem::path folder;  ///< the folder it lies in (its run's vtk/ is there)
};

/// Reads the checkpoint `file` for the case `spec` and checks their inputs
/// (check_restart_inputs). A checkpoint in the run's own staging folder `<output.dir>.partial/`
/// (left by a run that was killed) is moved with its folder to `<output.dir>.restart/` first,
/// since the new run starts by clearing its staging folder. Throws std::runtime_error naming the
/// file and the problem.
RestartSource load_restart(const std::string& file, const CaseSpec& spec);

/// Copies the restarted run's earlier VTK frames into `vtk`; warns when some are missing.
void carry_vtk_frames(const RestartSource& from, VtkWriter& vtk, bool quiet);

/// The options every run command sets: periodic checkpoints into out's staging folder every
/// spec.run.checkpoint_interval, a stop at the next sample on SIGINT or SIGTERM, and the
/// restart's checkpoint, if any.
void set_checkpoint_options(RunOptions& run, const CaseSpec& spec, const OutputDirectory& out,
                            const RestartSource* restart);

/// simulate() with the signal handlers installed (InterruptGuard). An exception (a checkpoint
/// that does not fit, one that cannot be written) is reported on stderr; then `code` is 1 for a
/// restart (bad input) or 2, and the result is empty.
std::optional<SimulationResult> simulate_guarded(const CaseSpec& spec, BuiltModel& model,
                                                 const RunOptions& run, bool restart, int& code);

/// Leaves a run whose result files `write_results` writes into out.staging(): with the
/// checkpoint, and then
/// - completed: commits them (`<dir>/`), returns 0;
/// - failed or interrupted: moves them to `<dir>.failed/`, prints what happened, where the
///   results and the checkpoint are, and how to continue; returns 2 (failed) or 130 (interrupted);
/// - results that cannot be written (disk full, no permission): says so, leaves `<dir>/` as it
///   was, returns 2.
int finish_run(OutputDirectory& out, const SimulationResult& result,
               const RunCommandOptions& command,
               const std::function<void(const std::filesystem::path& staging)>& write_results);

}  // namespace fiberdem
