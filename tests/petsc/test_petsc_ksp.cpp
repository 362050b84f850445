// The PETSc KSP back-end on its own: solves against a direct solution, the options and their
// precedence, non-convergence as a result and PETSc errors as messages.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "integrators/petsc/petsc_backend.hpp"
#include "integrators/petsc/petsc_ksp_solver.hpp"

namespace fiberdem {
namespace {

/// A fiber-like Newton matrix: block tridiagonal over `bodies` bodies with dense 6x6 blocks,
/// diagonally dominant by `dominance` (1: barely), in CSC.
struct CscMatrix {
  std::size_t n = 0;
  std::vector<std::int64_t> starts, rows;
  std::vector<double> values;
  Eigen::MatrixXd dense;
};

CscMatrix block_tridiagonal(std::size_t bodies, double dominance, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  CscMatrix m;
  m.n = 6 * bodies;
  m.dense = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m.n), static_cast<Eigen::Index>(m.n));
  for (std::size_t j = 0; j < bodies; ++j)
    for (std::size_t i = j > 0 ? j - 1 : 0; i <= std::min(j + 1, bodies - 1); ++i)
      for (int c = 0; c < 6; ++c)
        for (int r = 0; r < 6; ++r)
          m.dense(static_cast<Eigen::Index>(6 * i + r), static_cast<Eigen::Index>(6 * j + c)) =
              u(rng);
  for (Eigen::Index k = 0; k < m.dense.rows(); ++k)
    m.dense(k, k) = dominance * m.dense.row(k).cwiseAbs().sum();
  m.starts.push_back(0);
  for (Eigen::Index c = 0; c < m.dense.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.dense.rows(); ++r)
      if (m.dense(r, c) != 0.0) m.rows.push_back(r), m.values.push_back(m.dense(r, c));
    m.starts.push_back(static_cast<std::int64_t>(m.rows.size()));
  }
  return m;
}

std::vector<double> random_vector(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> b(n);
  for (double& v : b) v = u(rng);
  return b;
}

double residual_norm(const CscMatrix& m, const std::vector<double>& b,
                     const std::vector<double>& x) {
  const Eigen::Map<const Eigen::VectorXd> bb(b.data(), static_cast<Eigen::Index>(b.size()));
  const Eigen::Map<const Eigen::VectorXd> xx(x.data(), static_cast<Eigen::Index>(x.size()));
  return (bb - m.dense * xx).norm();
}

/// The matrix's pattern and values into the solver.
void load(PetscKspSolver& s, const CscMatrix& m) {
  s.set_pattern(m.n, m.starts, m.rows);
  s.setup(m.values);
}

TEST(PetscKsp, DefaultSolvesAFiberMatrixExactlyInOneIteration) {
  const CscMatrix m = block_tridiagonal(30, 1.05, 1);
  PetscKspSolver s({""});
  load(s, m);
  const std::vector<double> b = random_vector(m.n, 2);
  std::vector<double> x(m.n);
  ASSERT_TRUE(s.solve(b, x, 0.0)) << s.last_failure();
  const Eigen::VectorXd direct = m.dense.partialPivLu().solve(
      Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(m.n)));
  for (std::size_t k = 0; k < m.n; ++k)
    EXPECT_NEAR(x[k], direct[static_cast<Eigen::Index>(k)], 1e-9);
  // ILU(0) of a block-tridiagonal matrix with dense blocks is its LU.
  EXPECT_EQ(s.iterations(), 1);
  EXPECT_EQ(s.description(), "gmres, bjacobi");
  // New values in the same pattern: set up again, solved again.
  CscMatrix scaled = m;
  for (double& v : scaled.values) v *= 2.0;
  scaled.dense *= 2.0;
  s.setup(scaled.values);
  ASSERT_TRUE(s.solve(b, x, 0.0));
  EXPECT_LT(residual_norm(scaled, b, x), 1e-9);
  EXPECT_EQ(s.iterations(), 2);
}

// The distributed back-end (an MPIAIJ matrix and parallel vectors on PETSC_COMM_WORLD), here on
// the one rank of the test: its rows are all rows, and it solves as the serial one. (Two ranks:
// tests/petsc/distributed_runs.py.) Its rows are read from and written to the full-length spans
// at their place, nothing else.
TEST(PetscKsp, TheDistributedBackEndOnOneRankSolvesAsTheSerialOne) {
  const CscMatrix m = block_tridiagonal(20, 1.05, 3);
  LinearSolverOptions options;
  options.distributed = true;
  options.first_row = 0;
  options.last_row = m.n;
  PetscKspSolver distributed(options), serial({""});
  load(distributed, m);
  load(serial, m);
  const std::vector<double> b = random_vector(m.n, 4);
  std::vector<double> x(m.n), y(m.n);
  ASSERT_TRUE(distributed.solve(b, x, 0.0)) << distributed.last_failure();
  ASSERT_TRUE(serial.solve(b, y, 0.0));
  for (std::size_t k = 0; k < m.n; ++k) EXPECT_NEAR(x[k], y[k], 1e-12 * (1.0 + std::abs(y[k])));
  EXPECT_EQ(distributed.iterations(), 1);
  EXPECT_LT(residual_norm(m, b, x), 1e-9);
  // Rows that are not this rank's: refused at construction when out of order, at the pattern
  // when beyond the matrix.
  LinearSolverOptions backwards = options;
  backwards.first_row = 12, backwards.last_row = 6;
  EXPECT_THROW(PetscKspSolver{backwards}, LinearSolverError);
  LinearSolverOptions beyond = options;
  beyond.last_row = m.n + 6;
  PetscKspSolver too_many(beyond);
  EXPECT_THROW(too_many.set_pattern(m.n, m.starts, m.rows), LinearSolverError);
}

TEST(PetscKsp, AnAbsoluteToleranceBoundsTheTrueResidual) {
  // Jacobi preconditioning: several iterations, stopped by the absolute bound (SUNDIALS' use).
  const CscMatrix m = block_tridiagonal(40, 1.5, 3);
  PetscKspSolver s({"-pc_type jacobi"});
  load(s, m);
  const std::vector<double> b = random_vector(m.n, 4);
  std::vector<double> x(m.n);
  const double bound =
      1e-4 * Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(m.n)).norm();
  ASSERT_TRUE(s.solve(b, x, bound)) << s.last_failure();
  EXPECT_GT(s.iterations(), 1);
  EXPECT_LE(s.residual_norm(), bound);
  EXPECT_LE(residual_norm(m, b, x), 1.0001 * bound);  // the unpreconditioned, true residual
}

TEST(PetscKsp, CaseOptionsChooseTheMethodAndTheEnvironmentWins) {
  {
    PetscKspSolver s({"-ksp_type bcgs -pc_type jacobi"});
    EXPECT_EQ(s.description(), "bcgs, jacobi");
  }
  ASSERT_EQ(setenv("PETSC_OPTIONS", "-pc_type none", 1), 0);
  PetscKspSolver s({"-ksp_type bcgs -pc_type jacobi"});
  unsetenv("PETSC_OPTIONS");
  EXPECT_EQ(s.description(), "bcgs, none");
  // Each solver has its own options: a later one with none gets the defaults.
  PetscKspSolver plain({""});
  EXPECT_EQ(plain.description(), "gmres, bjacobi");
}

TEST(PetscKsp, NonConvergenceIsAResultWithTheReason) {
  const CscMatrix m = block_tridiagonal(40, 1.0, 5);
  PetscKspSolver s({"-pc_type none -ksp_max_it 2"});
  load(s, m);
  const std::vector<double> b = random_vector(m.n, 6);
  std::vector<double> x(m.n);
  EXPECT_FALSE(s.solve(b, x, 0.0));
  EXPECT_NE(s.last_failure().find("DIVERGED_ITS after 2 iterations"), std::string::npos)
      << s.last_failure();
  EXPECT_NE(s.last_failure().find("gmres, none"), std::string::npos) << s.last_failure();
}

TEST(PetscKsp, PetscErrorsNameTheCallAndPetscsReason) {
  try {
    PetscKspSolver s({"-ksp_type no_such_method"});
    FAIL() << "an unknown KSP type was accepted";
  } catch (const LinearSolverError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("PETSc KSPSetFromOptions failed"), std::string::npos) << message;
    EXPECT_NE(message.find("no_such_method"), std::string::npos) << message;
  }
  // PETSc itself is still usable after an error.
  PetscKspSolver s({""});
  EXPECT_EQ(s.description(), "gmres, bjacobi");
}

TEST(PetscKsp, MisuseIsRefused) {
  const CscMatrix m = block_tridiagonal(3, 2.0, 7);
  PetscKspSolver s({""});
  EXPECT_THROW(s.setup(m.values), LinearSolverError);
  s.set_pattern(m.n, m.starts, m.rows);
  EXPECT_THROW(s.set_pattern(m.n, m.starts, m.rows), LinearSolverError);
  std::vector<double> short_values(m.values.begin(), m.values.end() - 1);
  EXPECT_THROW(s.setup(short_values), LinearSolverError);
}

}  // namespace
}  // namespace fiberdem
