#include "integrators/petsc/petsc_ksp_solver.hpp"

#include <fmt/format.h>

#include <climits>
#include <cstdlib>
#include <initializer_list>
#include <string_view>

#include "integrators/petsc/petsc_backend.hpp"

namespace fiberdem {
namespace {

constexpr const char* kDefaults =
    "-ksp_type gmres -pc_type bjacobi -sub_pc_type ilu -ksp_rtol 1e-10 -ksp_max_it 200";

/// Makes `options` PETSc's default database for a scope: objects read their options when they
/// are set up (block Jacobi makes its sub-solvers then), so every call that may set up runs
/// under it.
class OptionsScope {
 public:
  explicit OptionsScope(PetscOptions options) {
    check_petsc(PetscOptionsPush(options), "PetscOptionsPush");
  }
  ~OptionsScope() { PetscOptionsPop(); }
  OptionsScope(const OptionsScope&) = delete;
  OptionsScope& operator=(const OptionsScope&) = delete;
};

constexpr std::size_t npos = static_cast<std::size_t>(-1);

bool name_is(const char* name, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (std::string_view(name) == n) return true;
  return false;
}

}  // namespace

PetscKspSolver::PetscKspSolver(const LinearSolverOptions& options)
    : distributed_(options.distributed),
      first_row_(options.first_row),
      last_row_(options.last_row) {
  if (distributed_ && last_row_ < first_row_)
    throw LinearSolverError(
        "PETSc back-end: a distributed solve with its last row before its first");
  try {
    configure(options);
  } catch (const LinearSolverError& e) {
    release();  // no destructor runs for an object whose constructor throws
    throw LinearSolverError(
        fmt::format("integrator.petsc.options \"{}\": {}", options.options, e.what()));
  }
}

void PetscKspSolver::configure(const LinearSolverOptions& options) {
  initialise_petsc();
  check_petsc(PetscOptionsCreate(&options_), "PetscOptionsCreate");
  check_petsc(PetscOptionsInsertString(options_, kDefaults), "PetscOptionsInsertString (defaults)");
  check_petsc(PetscOptionsInsertString(options_, options.options.c_str()),
              fmt::format("reading [integrator.petsc] options \"{}\"", options.options).c_str());
  if (const char* environment = std::getenv("PETSC_OPTIONS"))
    check_petsc(PetscOptionsInsertString(options_, environment),
                "PetscOptionsInsertString (PETSC_OPTIONS)");
  const OptionsScope scope(options_);
  check_petsc(KSPCreate(communicator(), &ksp_), "KSPCreate");
  check_petsc(KSPSetFromOptions(ksp_), "KSPSetFromOptions");
  // Right preconditioning and the unpreconditioned norm, so that the tolerance bounds the true
  // residual, where the method allows it and the options did not choose otherwise.
  KSPType type = nullptr;
  check_petsc(KSPGetType(ksp_, &type), "KSPGetType");
  PetscBool side = PETSC_FALSE, norm = PETSC_FALSE;
  PetscOptionsHasName(options_, nullptr, "-ksp_pc_side", &side);
  PetscOptionsHasName(options_, nullptr, "-ksp_norm_type", &norm);
  if (!side && !norm && name_is(type, {KSPGMRES, KSPFGMRES, KSPLGMRES, KSPBCGS, KSPGCR})) {
    check_petsc(KSPSetPCSide(ksp_, PC_RIGHT), "KSPSetPCSide");
    check_petsc(KSPSetNormType(ksp_, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType");
  }
  check_petsc(KSPConvergedDefaultCreate(&default_test_), "KSPConvergedDefaultCreate");
  check_petsc(KSPSetConvergenceTest(ksp_, &PetscKspSolver::converged, this, nullptr),
              "KSPSetConvergenceTest");
  PetscReal rtol = 0, abstol = 0, dtol = 0;
  PetscInt max_it = 0;
  check_petsc(KSPGetTolerances(ksp_, &rtol, &abstol, &dtol, &max_it), "KSPGetTolerances");
  relative_tolerance_ = rtol;
}

PetscErrorCode PetscKspSolver::converged(KSP ksp, PetscInt iteration, PetscReal norm,
                                         KSPConvergedReason* reason, void* self_pointer) {
  auto* self = static_cast<PetscKspSolver*>(self_pointer);
  PetscErrorCode e = KSPConvergedDefault(ksp, iteration, norm, reason, self->default_test_);
  // Not at iteration 0: the caller has tested b itself (SUNDIALS does), and the solution vector
  // is only built from the Krylov space after an iteration.
  if (e != 0 || *reason != KSP_CONVERGED_ITERATING || !(self->weighted_tolerance_ > 0.0) ||
      iteration == 0)
    return e;
  Vec r = nullptr;
  if ((e = KSPBuildResidual(ksp, self->work_, self->residual_vector_, &r)) != 0) return e;
  if ((e = VecPointwiseMult(r, r, self->weights_)) != 0) return e;
  PetscReal weighted = 0.0;
  if ((e = VecNorm(r, NORM_2, &weighted)) != 0) return e;
  if (weighted <= self->weighted_tolerance_) *reason = KSP_CONVERGED_ATOL;
  return 0;
}

PetscKspSolver::~PetscKspSolver() {
  release();
}

void PetscKspSolver::release() {
  if (weights_) VecDestroy(&weights_);
  if (work_) VecDestroy(&work_);
  if (residual_vector_) VecDestroy(&residual_vector_);
  if (default_test_) KSPConvergedDefaultDestroy(default_test_);
  default_test_ = nullptr;
  if (b_) VecDestroy(&b_);
  if (x_) VecDestroy(&x_);
  if (matrix_) MatDestroy(&matrix_);
  if (ksp_) KSPDestroy(&ksp_);
  if (options_) PetscOptionsDestroy(&options_);
}

void PetscKspSolver::set_pattern(std::size_t n, std::span<const std::int64_t> column_starts,
                                 std::span<const std::int64_t> row_indices) {
  if (matrix_) throw LinearSolverError("PETSc back-end: the pattern is set once");
  if (n > static_cast<std::size_t>(INT_MAX) ||
      row_indices.size() > static_cast<std::size_t>(INT_MAX))
    throw LinearSolverError(fmt::format(
        "PETSc back-end: {} unknowns and {} nonzeros exceed Debian's PETSc, built with 32-bit "
        "indices",
        n, row_indices.size()));
  n_ = n;
  if (!distributed_) first_row_ = 0, last_row_ = n;
  if (last_row_ > n) throw LinearSolverError("PETSc back-end: this rank's rows exceed the matrix");
  // CSC -> CSR of this rank's rows: count per row, then place column by column (rows within a
  // column ascend, so columns within a row do too).
  const std::size_t m = last_row_ - first_row_;
  const auto own = [&](std::int64_t r) {
    return static_cast<std::size_t>(r) >= first_row_ && static_cast<std::size_t>(r) < last_row_;
  };
  row_starts_.assign(m + 1, 0);
  for (const std::int64_t r : row_indices)
    if (own(r)) ++row_starts_[static_cast<std::size_t>(r) - first_row_ + 1];
  for (std::size_t i = 0; i < m; ++i) row_starts_[i + 1] += row_starts_[i];
  std::vector<PetscInt> next(row_starts_.begin(), row_starts_.end() - 1);
  columns_.resize(static_cast<std::size_t>(row_starts_[m]));
  csr_of_csc_.assign(row_indices.size(), npos);
  for (std::size_t c = 0; c < n; ++c)
    for (auto k = static_cast<std::size_t>(column_starts[c]);
         k < static_cast<std::size_t>(column_starts[c + 1]); ++k) {
      if (!own(row_indices[k])) continue;
      const auto row = static_cast<std::size_t>(row_indices[k]) - first_row_;
      const auto at = static_cast<std::size_t>(next[row]++);
      columns_[at] = static_cast<PetscInt>(c);
      csr_of_csc_[k] = at;
    }
  values_.assign(columns_.size(), 0.0);
  const auto size = static_cast<PetscInt>(n), local = static_cast<PetscInt>(m);
  if (distributed_) {
    check_petsc(
        MatCreateMPIAIJWithArrays(PETSC_COMM_WORLD, local, local, size, size, row_starts_.data(),
                                  columns_.data(), values_.data(), &matrix_),
        "MatCreateMPIAIJWithArrays");
    for (Vec* v : {&b_, &x_, &weights_})
      check_petsc(VecCreateMPIWithArray(PETSC_COMM_WORLD, 1, local, size, nullptr, v),
                  "VecCreateMPIWithArray");
    for (Vec* v : {&work_, &residual_vector_})
      check_petsc(VecCreateMPI(PETSC_COMM_WORLD, local, size, v), "VecCreateMPI");
    return;
  }
  check_petsc(MatCreateSeqAIJWithArrays(PETSC_COMM_SELF, size, size, row_starts_.data(),
                                        columns_.data(), values_.data(), &matrix_),
              "MatCreateSeqAIJWithArrays");
  for (Vec* v : {&b_, &x_, &weights_})
    check_petsc(VecCreateSeqWithArray(PETSC_COMM_SELF, 1, size, nullptr, v),
                "VecCreateSeqWithArray");
  for (Vec* v : {&work_, &residual_vector_})
    check_petsc(VecCreateSeq(PETSC_COMM_SELF, size, v), "VecCreateSeq");
}

void PetscKspSolver::setup(std::span<const double> values) {
  if (!matrix_ || values.size() != csr_of_csc_.size())
    throw LinearSolverError("PETSc back-end: setup before set_pattern, or values of another size");
  for (std::size_t k = 0; k < values.size(); ++k)
    if (csr_of_csc_[k] != npos) values_[csr_of_csc_[k]] = values[k];
  if (distributed_) {
    const auto size = static_cast<PetscInt>(n_);
    const auto local = static_cast<PetscInt>(last_row_ - first_row_);
    check_petsc(MatUpdateMPIAIJWithArrays(matrix_, local, local, size, size, row_starts_.data(),
                                          columns_.data(), values_.data()),
                "MatUpdateMPIAIJWithArrays");
  } else {
    // The arrays are the matrix's own: assembly marks the values as changed for the
    // preconditioner.
    check_petsc(MatAssemblyBegin(matrix_, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
    check_petsc(MatAssemblyEnd(matrix_, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  }
  const OptionsScope scope(options_);
  check_petsc(KSPSetOperators(ksp_, matrix_, matrix_), "KSPSetOperators");
  check_petsc(KSPSetUp(ksp_), "KSPSetUp");
}

bool PetscKspSolver::solve(std::span<const double> b, std::span<double> x, double tolerance,
                           std::span<const double> weights) {
  if (b.size() != n_ || x.size() != n_ || (!weights.empty() && weights.size() != n_))
    throw LinearSolverError("PETSc back-end: a solve of the wrong size");
  const OptionsScope scope(options_);
  const bool weighted = tolerance > 0.0 && !weights.empty();
  weighted_tolerance_ = weighted ? tolerance : 0.0;
  const double absolute = tolerance > 0.0 && !weighted ? tolerance : 1e-50;
  check_petsc(KSPSetTolerances(ksp_, relative_tolerance_, absolute, PETSC_DEFAULT, PETSC_DEFAULT),
              "KSPSetTolerances");
  // (this rank's rows of the full-length spans)
  check_petsc(VecPlaceArray(b_, b.data() + first_row_), "VecPlaceArray");
  check_petsc(VecPlaceArray(x_, x.data() + first_row_), "VecPlaceArray");
  if (weighted) check_petsc(VecPlaceArray(weights_, weights.data() + first_row_), "VecPlaceArray");
  check_petsc(VecSet(x_, 0.0), "VecSet");  // the initial guess is zero: make the vector so
  const PetscErrorCode solved = KSPSolve(ksp_, b_, x_);
  VecResetArray(b_);
  VecResetArray(x_);
  if (weighted) VecResetArray(weights_);
  check_petsc(solved, "KSPSolve");
  KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
  PetscInt its = 0;
  PetscReal residual = 0.0;
  check_petsc(KSPGetConvergedReason(ksp_, &reason), "KSPGetConvergedReason");
  check_petsc(KSPGetIterationNumber(ksp_, &its), "KSPGetIterationNumber");
  check_petsc(KSPGetResidualNorm(ksp_, &residual), "KSPGetResidualNorm");
  iterations_ += its;
  residual_ = residual;
  if (reason > 0) {
    last_failure_.clear();
    return true;
  }
  last_failure_ = fmt::format("KSP {}: {} after {} iterations, residual {:.3g}", description(),
                              KSPConvergedReasons[reason], its, residual);
  return false;
}

std::string PetscKspSolver::description() const {
  KSPType ksp_type = nullptr;
  PC pc = nullptr;
  PCType pc_type = nullptr;
  KSPGetType(ksp_, &ksp_type);
  KSPGetPC(ksp_, &pc);
  if (pc) PCGetType(pc, &pc_type);
  return fmt::format("{}, {}", ksp_type ? ksp_type : "?", pc_type ? pc_type : "?");
}

}  // namespace fiberdem
