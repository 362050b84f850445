#pragma once
/// The sweep's aggregate (README, Sweeps): sweep.csv with one row per point, the varied keys
/// and the metrics of its summary.json, and sweep.json with the same plus the status and error
/// of every point. Any rank may write it at any time; points not finished are listed with
/// status "pending" or "failed", and both files are replaced atomically, so the last writer
/// leaves the complete table.

#include <string>
#include <vector>

#include "sweep/sweep_plan.hpp"
#include "sweep/sweep_runner.hpp"

namespace fiberdem {

/// The metric columns: dotted paths into a point's summary.json (and the record's wall times).
const std::vector<std::string>& sweep_metric_columns();

struct SweepTableCounts {
  int finished = 0, failed = 0, pending = 0;
};

/// Reads every point's record and summary and writes <dir>/sweep.csv and <dir>/sweep.json.
SweepTableCounts write_sweep_table(const SweepPlan& plan, const std::vector<PointTask>& tasks);

}  // namespace fiberdem
