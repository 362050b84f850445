#pragma once
/// `fiberdem sweep SWEEP.toml [--collect]` (README, Sweeps): expands the sweep, runs this rank's
/// points that are not finished, then writes sweep.csv, sweep.json and the plots.

#include <string>

#include "sweep/sweep_plan.hpp"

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

/// The same for a plan already read (fiberdem compare runs its points this way).
int run_sweep(const SweepPlan& plan, const SweepOptions& options);

}  // namespace fiberdem
