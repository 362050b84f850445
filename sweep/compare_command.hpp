#pragma once
/// `fiberdem compare FILE` (README, Method comparison): a sweep file with a [compare] table
/// (sweep_plan.hpp). Runs its points like `fiberdem sweep`, then compares every point with the
/// reference point of its group (the same value of compare.group): errors in F_S^p, F_R^p,
/// t_R and v_w, the energy-budget error, wall time, steps, right-hand sides, Newton
/// iterations and factorisations; shows that the reference and the check agree. Writes
/// compare.md, compare.csv and compare_<group value>.png (error against cost) into the sweep's
/// dir through analysis/compare_methods.py.

#include "sweep/sweep_command.hpp"

namespace fiberdem {

/// Exit codes as sweep_command; 1 also when [compare] does not pick exactly one reference and
/// one check point (and at most one default) in every group.
int compare_command(const SweepOptions& options);

}  // namespace fiberdem
