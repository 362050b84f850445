#pragma once
/// Which share of a sweep this process takes when started by an MPI launcher
/// (`mpirun -np N fiberdem sweep ...`): the launcher's rank and size, read from the
/// environment it sets (Open MPI, MPICH's Hydra). No MPI library is needed for that: the
/// ranks never talk to each other, they split the points by a rule every rank computes alike.

namespace fiberdem {

struct LauncherRank {
  int rank = 0;
  int size = 1;
  int local_size = 1;  ///< ranks on this machine (they share its cores)
};

/// {0, 1} outside a launcher. Throws std::runtime_error for an inconsistent environment.
LauncherRank launcher_rank();

}  // namespace fiberdem
