#pragma once
/// A SUNLinearSolver over a SparseLinearSolver back-end (integrators/sparse_linear_solver.hpp),
/// so that CVODE, IDA and ARKStep solve their Newton systems A = I - gamma J (or IDA's
/// dF/dy + c dF/dy') with any registered back-end: the matrix stays SUNDIALS' CSC sparse matrix,
/// filled by the Jacobian callback as for KLU, and its values go to the back-end at each setup.
///
/// Type SUNLINEARSOLVER_MATRIX_ITERATIVE: the solvers then pass a tolerance to each solve, a
/// bound on the residual in their error-weighted 2-norm (the scaling vectors are taken), and
/// read the iteration count, so that an iterative back-end stops as soon as the Newton iteration
/// allows. A solve that does not converge is a recoverable failure (the solver shortens the
/// step); a back-end error is unrecoverable, and its message goes to on_error.

#include <functional>
#include <string>

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

#include "integrators/sparse_linear_solver.hpp"

namespace fiberdem {

/// The returned solver refers to backend, which must outlive it; free it with SUNLinSolFree.
SUNLinearSolver make_sundials_linear_solver(SparseLinearSolver& backend, SUNContext ctx,
                                            std::function<void(const std::string&)> on_error);

}  // namespace fiberdem
