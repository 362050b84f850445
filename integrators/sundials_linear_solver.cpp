#include "integrators/sundials_linear_solver.hpp"

#include <sunmatrix/sunmatrix_sparse.h>

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

namespace fiberdem {
namespace {

struct Content {
  SparseLinearSolver* backend = nullptr;
  std::function<void(const std::string&)> on_error;
  bool has_pattern = false;
  int last_iterations = 0;
  N_Vector residual = nullptr;  ///< b - A x of the last solve (IDA asks for it)
  N_Vector weights = nullptr;   ///< the solver's error weights (set before each solve)
  sunindextype last_flag = SUNLS_SUCCESS;
};

Content& content(SUNLinearSolver s) {
  return *static_cast<Content*>(s->content);
}

SUNLinearSolver_Type get_type(SUNLinearSolver) {
  return SUNLINEARSOLVER_MATRIX_ITERATIVE;
}

SUNLinearSolver_ID get_id(SUNLinearSolver) {
  return SUNLINEARSOLVER_CUSTOM;
}

/// Runs body, turning a back-end error into SUNLS_PACKAGE_FAIL_UNREC with its message reported.
template <class Body>
int guarded(Content& c, Body&& body) {
  try {
    c.last_flag = body();
  } catch (const std::exception& e) {
    if (c.on_error) c.on_error(e.what());
    c.last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  }
  return static_cast<int>(c.last_flag);
}

int setup(SUNLinearSolver s, SUNMatrix a) {
  Content& c = content(s);
  return guarded(c, [&] {
    if (SUNMatGetID(a) != SUNMATRIX_SPARSE || SUNSparseMatrix_SparseType(a) != CSC_MAT)
      throw LinearSolverError("the linear solver back-end needs a CSC sparse matrix");
    const auto n = static_cast<std::size_t>(SUNSparseMatrix_Columns(a));
    const sunindextype* starts = SUNSparseMatrix_IndexPointers(a);
    const std::size_t nonzeros = static_cast<std::size_t>(starts[n]);
    if (!c.has_pattern) {
      // sunindextype is int64_t in Debian's build (sundials_config.h); the pattern is fixed for
      // the run (BlockJacobian), so it is taken once.
      static_assert(sizeof(sunindextype) == sizeof(std::int64_t));
      c.backend->set_pattern(
          n, std::span(reinterpret_cast<const std::int64_t*>(starts), n + 1),
          std::span(reinterpret_cast<const std::int64_t*>(SUNSparseMatrix_IndexValues(a)),
                    nonzeros));
      c.has_pattern = true;
    }
    c.backend->setup(std::span<const double>(SUNSparseMatrix_Data(a), nonzeros));
    return SUNLS_SUCCESS;
  });
}

int solve(SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, realtype tolerance) {
  Content& c = content(s);
  return guarded(c, [&] {
    const auto n = static_cast<std::size_t>(N_VGetLength(b));
    const std::int64_t before = c.backend->iterations();
    // With the weights the tolerance is the solver's own, in its weighted norm. Without them
    // SUNDIALS divides it by the mean weight, which misjudges a state whose components differ
    // by orders of magnitude in scale (positions, quaternions, velocities).
    std::span<const double> weights;
    if (c.weights) weights = std::span<const double>(N_VGetArrayPointer(c.weights), n);
    const bool converged = c.backend->solve(std::span<const double>(N_VGetArrayPointer(b), n),
                                            std::span<double>(N_VGetArrayPointer(x), n),
                                            tolerance > 0.0 ? tolerance : 0.0, weights);
    c.last_iterations = static_cast<int>(c.backend->iterations() - before);
    if (!c.residual) c.residual = N_VClone(b);
    if (!c.residual || SUNMatMatvec(a, x, c.residual) != 0)
      throw LinearSolverError("computing the residual of the linear solve failed");
    N_VLinearSum(1.0, b, -1.0, c.residual, c.residual);
    return converged ? SUNLS_SUCCESS : SUNLS_CONV_FAIL;
  });
}

int num_iters(SUNLinearSolver s) {
  return content(s).last_iterations;
}

realtype res_norm(SUNLinearSolver s) {
  return content(s).backend->residual_norm();
}

/// s1 scales the residual (left scaling); s2, the solution, is not needed: the back-end solves
/// the unscaled system and measures its residual in s1's weighted norm.
int set_scaling_vectors(SUNLinearSolver s, N_Vector s1, N_Vector) {
  content(s).weights = s1;
  return SUNLS_SUCCESS;
}

N_Vector residual(SUNLinearSolver s) {
  return content(s).residual;
}

sunindextype last_flag(SUNLinearSolver s) {
  return content(s).last_flag;
}

int free_solver(SUNLinearSolver s) {
  if (!s) return SUNLS_SUCCESS;
  auto* c = static_cast<Content*>(s->content);
  if (c && c->residual) N_VDestroy(c->residual);
  delete c;
  s->content = nullptr;
  SUNLinSolFreeEmpty(s);
  return SUNLS_SUCCESS;
}

}  // namespace

SUNLinearSolver make_sundials_linear_solver(SparseLinearSolver& backend, SUNContext ctx,
                                            std::function<void(const std::string&)> on_error) {
  SUNLinearSolver s = SUNLinSolNewEmpty(ctx);
  if (!s) throw std::runtime_error("SUNLinSolNewEmpty failed");
  s->content = new Content{&backend, std::move(on_error)};
  s->ops->gettype = get_type;
  s->ops->getid = get_id;
  s->ops->setup = setup;
  s->ops->solve = solve;
  s->ops->numiters = num_iters;
  s->ops->resnorm = res_norm;
  s->ops->resid = residual;
  s->ops->setscalingvectors = set_scaling_vectors;
  s->ops->lastflag = last_flag;
  s->ops->free = free_solver;
  return s;
}

}  // namespace fiberdem
