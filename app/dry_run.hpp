#pragma once
/// `fiberdem run --dry-run CASE`: validates the case as a run would (the case, the model, the
/// integrator, the packing file), prints to stdout the resolved case (every default filled in:
/// summary.json's "inputs") with the model's size and critical steps, and estimates of the run's
/// memory and wall time; writes no file.
///
/// Estimates: memory is the process's resident size with the model built plus the time series
/// the run keeps (rows x columns x 8 bytes, twice: the rows and a checkpoint of them). Wall time
/// comes from a trial: the integrator advances from the initial state for a few steps (its set-up,
/// not timed), then for about 50 steps or 2 s of wall time, and that rate (wall per simulated
/// second) is scaled to run.duration. A bed that changes its contacts (settling, an impact) changes
/// that rate, so the estimate holds within a factor of a few; packing (a case with [packing] but no
/// [bed] file) is not estimated, only reported.

#include "app/run_command.hpp"

namespace fiberdem {

/// Returns the exit code: 0, or 1 for a case that does not validate.
int dry_run_command(const RunCommandOptions& options);

}  // namespace fiberdem
