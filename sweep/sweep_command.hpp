#pragma once
/// `fiberdem sweep SWEEP.toml [--collect]` (README, Sweeps): expands the sweep, runs this rank's
/// points that are not finished, then writes sweep.csv, sweep.json and the plots.

#include <string>

namespace fiberdem {

struct SweepOptions {
  std::string file;
  bool collect = false;  ///< only gather the table and plots from what is finished
  bool dry_run = false;  ///< list the points and what each needs, run nothing
  int jobs = -1;         ///< overrides [sweep] jobs when >= 0
};

/// 0: every point of this rank finished; 1: bad sweep file; 2: some point failed; 130: stopped
/// by a signal.
int sweep_command(const SweepOptions& options);

}  // namespace fiberdem
