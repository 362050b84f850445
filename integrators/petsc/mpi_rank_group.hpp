#pragma once
/// The MPI implementation of RankGroup (integrators/rank_group.hpp): PETSC_COMM_WORLD, the
/// communicator the distributed PETSc back-end's matrix and vectors live on. Initialises PETSc
/// (and MPI) on first use.

#include <memory>

#include "integrators/rank_group.hpp"

namespace fiberdem {

/// Throws LinearSolverError when PETSc or MPI cannot start.
std::shared_ptr<const RankGroup> make_mpi_rank_group();

}  // namespace fiberdem
