#pragma once
/// The MPI ranks that advance one bed together (a distributed run, `mpirun -np N fiberdem run`),
/// as the integrators see them: a few collective operations, and nothing of MPI itself. The core
/// libraries stay free of MPI; the executable installs the MPI implementation
/// (integrators/petsc/mpi_rank_group.hpp) when it starts on more than one rank.
///
/// Every operation is collective: all ranks of the group call it, in the same order, with
/// spans of the same sizes; a rank that skips one deadlocks the run.

#include <cstddef>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace fiberdem {

class RankGroup {
 public:
  virtual ~RankGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Element-wise maximum over the ranks, in place; every rank gets the result.
  virtual void max(std::span<double> x) const = 0;
  /// Element-wise sum over the ranks, in place, in rank order (the same bits on every rank).
  virtual void sum(std::span<double> x) const = 0;
  /// x[starts[r], starts[r + 1]) is rank r's share (starts: size() + 1 entries, from 0 to
  /// x.size()): every rank receives every other rank's share in place.
  virtual void share(std::span<double> x, std::span<const std::size_t> starts) const = 0;
};

/// The group of this process: null outside a distributed run (one rank, no communication).
std::shared_ptr<const RankGroup> process_ranks();
/// Installed by the executable at start-up under mpirun; null: one rank.
void set_process_ranks(std::shared_ptr<const RankGroup> ranks);

/// Consecutive runs of bodies [first, last), in body order and covering them all, cut into
/// `parts` contiguous groups of whole runs balanced by body count: starts (parts + 1 entries,
/// body indices, from 0 to the last run's end). Groups may be empty where runs are fewer than
/// parts.
std::vector<std::size_t> balanced_run_partition(
    const std::vector<std::pair<std::size_t, std::size_t>>& runs, int parts);

}  // namespace fiberdem
