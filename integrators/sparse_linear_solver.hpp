#pragma once
/// A pluggable sparse linear solver for the Newton systems of the implicit methods, chosen by
/// integrator.linear_solver. "klu" is built into each method (SUNDIALS' KLU module; imex's
/// block-tridiagonal LU or KLU) and does not come through here. Other back-ends register a
/// factory at start-up: the PETSc KSP back-end (integrators/petsc/) is linked into the
/// executable, and kept out of the core test binary, where its 100-odd shared libraries would
/// add a few tenths of a second to every start.
///
/// Contract: one pattern for the life of the solver (CSC, n x n, sorted row indices per
/// column), new values at every setup(), any number of solve() calls after a setup().

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace fiberdem {

class SparseLinearSolver {
 public:
  virtual ~SparseLinearSolver() = default;

  /// The pattern, given once before the first setup().
  virtual void set_pattern(std::size_t n, std::span<const std::int64_t> column_starts,
                           std::span<const std::int64_t> row_indices) = 0;
  /// New values in the pattern's order (a factorisation or a preconditioner set-up). Throws
  /// LinearSolverError when the back-end fails.
  virtual void setup(std::span<const double> values) = 0;
  /// x = A^-1 b. tolerance > 0: a bound on the 2-norm of the residual, weighted when weights
  /// are given: |diag(weights) (b - A x)|_2 <= tolerance (what SUNDIALS' iterative-solver
  /// interface asks for, with its error weights); 0: the back-end's own (relative) tolerance.
  /// Returns false when the solve did not converge (a recoverable failure: the caller may
  /// shorten the step); throws LinearSolverError when the back-end fails.
  virtual bool solve(std::span<const double> b, std::span<double> x, double tolerance,
                     std::span<const double> weights = {}) = 0;

  /// Iterations of all solves so far (Krylov iterations; a direct solver counts one per solve).
  virtual std::int64_t iterations() const = 0;
  /// Residual 2-norm of the last solve.
  virtual double residual_norm() const = 0;
  /// e.g. "petsc (gmres, bjacobi)": the method as configured, for statistics and messages.
  virtual std::string description() const = 0;
  /// Why the last solve did not converge (empty when it did).
  virtual std::string last_failure() const = 0;
};

/// A back-end's failure (not a slow convergence): says which call failed and why.
struct LinearSolverError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Back-end options: `[integrator.petsc] options` for PETSc ("-ksp_type gmres -pc_type ...").
struct LinearSolverOptions {
  std::string options;
  /// A distributed solve (a run over MPI ranks, integrators/rank_group.hpp): this rank's rows
  /// [first_row, last_row) of the matrix and of every vector; the spans passed in stay full
  /// length, and only these rows are read or written. Not distributed: all rows, one process.
  bool distributed = false;
  std::size_t first_row = 0, last_row = 0;
};

using SparseLinearSolverFactory =
    std::function<std::unique_ptr<SparseLinearSolver>(const LinearSolverOptions&)>;

/// Makes `name` available as integrator.linear_solver (called once at start-up).
void register_sparse_linear_solver(const std::string& name, SparseLinearSolverFactory factory);

/// Names registered so far.
std::vector<std::string> registered_sparse_linear_solvers();

/// A solver of back-end `name`. Throws std::invalid_argument, saying how to get the back-end,
/// when this build or this executable has none of that name.
std::unique_ptr<SparseLinearSolver> make_sparse_linear_solver(const std::string& name,
                                                              const LinearSolverOptions& options);

}  // namespace fiberdem
