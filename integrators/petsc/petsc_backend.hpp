#pragma once
/// Registers the PETSc back-end as integrator.linear_solver = "petsc"
/// (integrators/sparse_linear_solver.hpp). PETSc (and MPI, where nothing started it) is
/// initialised at the first solver made, not at start-up: runs with "klu" never pay for it.

#include <petscsys.h>

#include <string>

namespace fiberdem {

void register_petsc_linear_solver();

/// Initialises PETSc once (with its signal handlers off: the run's own SIGINT/SIGTERM
/// checkpointing stays in charge) and finalises it at exit. Throws LinearSolverError.
void initialise_petsc();

/// "PETSc 3.18.5".
std::string petsc_version();

/// Throws LinearSolverError("PETSc <call> failed: <PETSc's message>") when error is not 0.
void check_petsc(PetscErrorCode error, const char* call);

}  // namespace fiberdem
