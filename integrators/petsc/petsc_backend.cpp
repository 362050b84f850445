#include "integrators/petsc/petsc_backend.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <memory>
#include <mutex>

#include "integrators/petsc/petsc_ksp_solver.hpp"
#include "integrators/sparse_linear_solver.hpp"

namespace fiberdem {
namespace {

/// PETSc's message for the error being raised: it reports through the error handler, with the
/// message at the point of origin (PETSC_ERROR_INITIAL) and empty ones as the error climbs.
thread_local std::string pending_message;

PetscErrorCode record_error(MPI_Comm, int, const char* function, const char*, PetscErrorCode code,
                            PetscErrorType type, const char* message, void*) {
  if (type == PETSC_ERROR_INITIAL)
    pending_message = fmt::format("{} (in {})", message && *message ? message : "", function);
  return code;
}

}  // namespace

void check_petsc(PetscErrorCode error, const char* call) {
  if (error == 0) return;
  std::string detail = std::move(pending_message);
  pending_message.clear();
  if (detail.empty()) {
    const char* text = nullptr;
    PetscErrorMessage(error, &text, nullptr);
    detail = text ? text : fmt::format("error {}", static_cast<int>(error));
  }
  throw LinearSolverError(fmt::format("PETSc {} failed: {}", call, detail));
}

void initialise_petsc() {
  static std::once_flag once;
  static PetscErrorCode result = 0;
  std::call_once(once, [] {
    PetscBool initialised = PETSC_FALSE;
    PetscInitialized(&initialised);
    if (!initialised) {
      // PETSc's signal handlers would take SIGINT and SIGTERM from the run's checkpointing.
      static char program[] = "fiberdem", no_signals[] = "-no_signal_handler";
      static char* arguments[] = {program, no_signals, nullptr};
      static int count = 2;
      static char** vector = arguments;
      result = PetscInitialize(&count, &vector, nullptr, nullptr);
      if (result == 0) std::atexit([] { PetscFinalize(); });
    }
    if (result == 0) PetscPushErrorHandler(record_error, nullptr);
  });
  check_petsc(result, "PetscInitialize");
}

std::string petsc_version() {
  return fmt::format("PETSc {}.{}.{}", PETSC_VERSION_MAJOR, PETSC_VERSION_MINOR,
                     PETSC_VERSION_SUBMINOR);
}

void register_petsc_linear_solver() {
  register_sparse_linear_solver("petsc", [](const LinearSolverOptions& options) {
    return std::make_unique<PetscKspSolver>(options);
  });
}

}  // namespace fiberdem
