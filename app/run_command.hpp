#pragma once
/// `fiberdem run CASE [--set key=value]... [--restart CHECKPOINT] [--dry-run]`: read, build,
/// simulate, write results.

#include <string>
#include <vector>

namespace fiberdem {

struct RunCommandOptions {
  std::string case_path;
  std::vector<std::string> overrides;
  bool quiet = false;    ///< no progress lines
  std::string restart;   ///< checkpoint to continue from (app/checkpoint.hpp), or empty
  bool dry_run = false;  ///< validate and print the resolved case with estimates, run nothing
  bool plots = true;     ///< run the plotting script after a completed run (not on MPI ranks > 0)
};

/// Returns the process exit code: 0 on success, 1 for bad input, 2 for a solver failure or
/// results that cannot be written, 130 when SIGINT or SIGTERM stopped the run (with a
/// checkpoint).
int run_command(const RunCommandOptions& options);

}  // namespace fiberdem
