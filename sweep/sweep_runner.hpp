#pragma once
/// Runs a sweep's points (sweep_plan.hpp) as separate `fiberdem` processes.
///
/// Layout under the sweep's dir:
///   points/<name>/         the point's run output (as `fiberdem run` writes it)
///   packings/<id>/         a packing made for points whose packing inputs differ from the
///                          base case's [bed] (id: a hash of those inputs; shared by all points
///                          with the same inputs; [sweep] packings moves this store)
///   records/<name>.json    what the sweep knows of a point: its overrides, status, exit code,
///                          wall times, the error
///   logs/<name>.log, logs/pack-<id>.log   the processes' stdout and stderr
///
/// Resume: a point is finished when points/<name>/summary.json exists and its record has the
/// same overrides; it is then not run again. A point directory whose record is missing or has
/// other overrides is never overwritten: the point is reported as a conflict. A failed point
/// (or one whose packing failed) is reported and the sweep goes on; the next invocation tries
/// it again. Under an MPI launcher, rank r of n runs the points assign_ranks gives it.

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "sweep/launcher_rank.hpp"
#include "sweep/sweep_plan.hpp"

namespace fiberdem {

/// What one point needs: its full overrides and, where the sweep packs for it, the packing.
struct PointTask {
  std::vector<std::string> overrides;          ///< [set], varied, output.dir and bed.file, as --set
  std::string packing_id;                      ///< empty: runs on the base case's bed (or has none)
  std::vector<std::string> packing_overrides;  ///< for `fiberdem pack`, when packing_id is set
};

/// Validates every point (read_case_file on the base with its overrides) and decides its
/// packing. Throws SweepError naming the point for a point the case reader refuses.
std::vector<PointTask> prepare_points(const SweepPlan& plan);

/// Points of this rank: points that share a packing stay on one rank (the packing is made
/// once); the groups go to ranks largest first, each to the least loaded. Every rank computes
/// the same split, so the ranks need no communication.
std::vector<std::size_t> assign_ranks(const std::vector<PointTask>& tasks, LauncherRank rank);

struct SweepCounts {
  int done = 0, failed = 0, skipped = 0;  ///< skipped: finished before this invocation
};

/// Runs this rank's points with at most `jobs` processes at a time, with progress on
/// `progress`; stops starting new ones after SIGINT/SIGTERM (passing the signal on).
SweepCounts run_points(const SweepPlan& plan, const std::vector<PointTask>& tasks,
                       const std::vector<std::size_t>& mine, int jobs, std::ostream& progress);

/// The record file of a point, and whether the point is finished (see above).
std::filesystem::path record_path(const SweepPlan& plan, const SweepPoint& point);
enum class PointState { pending, finished, conflict };
PointState point_state(const SweepPlan& plan, const SweepPoint& point, const PointTask& task);

/// True after SIGINT or SIGTERM reached run_points.
bool sweep_interrupted();

}  // namespace fiberdem
