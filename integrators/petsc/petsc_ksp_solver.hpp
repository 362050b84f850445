#pragma once
/// The PETSc back-end of integrator.linear_solver = "petsc": a KSP (Krylov method and
/// preconditioner) on the Newton matrix: serial (PETSC_COMM_SELF), or distributed over the ranks
/// of a run (PETSC_COMM_WORLD; LinearSolverOptions::distributed): an MPIAIJ matrix and parallel
/// vectors, each rank holding its own rows.
///
/// Default: GMRES, right-preconditioned, converging on the unpreconditioned residual (the norm
/// SUNDIALS' tolerance bounds), with block Jacobi and ILU(0) in each block. Why: the bond Newton
/// matrix of fibers is block tridiagonal in body order (6x6 blocks of each element with its
/// neighbours; fibers do not couple), and ILU(0) of a block-tridiagonal matrix with dense blocks
/// has no fill outside the pattern, so it is the exact LU: GMRES converges in one iteration per
/// solve, at the cost of a sparse LU. On one rank block Jacobi is one block; across ranks (a
/// distributed bond system) it stays a sound default where ILU itself is not available.
///
/// Options, later ones winning: these defaults, then `[integrator.petsc] options` of the case
/// ("-ksp_type bcgs -pc_type jacobi"), then the PETSC_OPTIONS environment variable (PETSc's
/// options database), so that a user can try a method without editing the case.

#include <petscksp.h>

#include <cstdint>
#include <string>
#include <vector>

#include "integrators/sparse_linear_solver.hpp"

namespace fiberdem {

class PetscKspSolver final : public SparseLinearSolver {
 public:
  explicit PetscKspSolver(const LinearSolverOptions& options);
  ~PetscKspSolver() override;
  PetscKspSolver(const PetscKspSolver&) = delete;
  PetscKspSolver& operator=(const PetscKspSolver&) = delete;

  void set_pattern(std::size_t n, std::span<const std::int64_t> column_starts,
                   std::span<const std::int64_t> row_indices) override;
  void setup(std::span<const double> values) override;
  bool solve(std::span<const double> b, std::span<double> x, double tolerance,
             std::span<const double> weights = {}) override;
  std::int64_t iterations() const override { return iterations_; }
  double residual_norm() const override { return residual_; }
  std::string description() const override;
  std::string last_failure() const override { return last_failure_; }

 private:
  void configure(const LinearSolverOptions& options);
  MPI_Comm communicator() const { return distributed_ ? PETSC_COMM_WORLD : PETSC_COMM_SELF; }
  /// Destroys what exists of the PETSc objects (null handles are skipped).
  void release();
  /// PETSc's default test (relative tolerance, divergence, iteration limit), then, with weights,
  /// the weighted norm of the true residual against the tolerance.
  static PetscErrorCode converged(KSP ksp, PetscInt iteration, PetscReal norm,
                                  KSPConvergedReason* reason, void* self);

  PetscOptions options_ = nullptr;  ///< this solver's options database (see the header)
  KSP ksp_ = nullptr;
  Mat matrix_ = nullptr;
  Vec b_ = nullptr, x_ = nullptr;
  Vec weights_ = nullptr, work_ = nullptr, residual_vector_ = nullptr;
  void* default_test_ = nullptr;     ///< KSPConvergedDefault's context
  double weighted_tolerance_ = 0.0;  ///< of the current solve; 0: no weighted test
  std::size_t n_ = 0;
  bool distributed_ = false;
  std::size_t first_row_ = 0, last_row_ = 0;  ///< this rank's rows (all where not distributed)
  // The matrix in CSR (PETSc's AIJ) of this rank's rows, on these arrays (the serial matrix's
  // own; the distributed one copies them); csr_of_csc_[k]: where CSC value k goes, or npos
  // for a row of another rank.
  std::vector<PetscInt> row_starts_, columns_;
  std::vector<PetscScalar> values_;
  std::vector<std::size_t> csr_of_csc_;
  double relative_tolerance_ = 1e-10;  ///< -ksp_rtol, after the options
  std::int64_t iterations_ = 0;
  double residual_ = 0.0;
  std::string last_failure_;
};

}  // namespace fiberdem
