// Every implicit method with the PETSc back-end gives the run it gives with KLU, to the
// integrator's tolerance (imex, whose linear solves PETSc's default does exactly: to round-off),
// counts its Krylov iterations, runs a bed with contacts, and stops with a message and a
// checkpoint when the linear solver cannot converge.
//
// The comparison is on a cantilever: a bed of colliding fibers is chaotic (KLU runs with rtol
// 1e-6 and 1.01e-6 of the falling-fiber bed differ by 40 % in the tips at the end), so two runs
// of it agree only statistically, whatever the linear solver.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "integrators/petsc/petsc_backend.hpp"
#include "integrators/sparse_linear_solver.hpp"
#include "tests/falling_fibers.hpp"

namespace fiberdem {
namespace {

/// A clamped 20-element fiber under a ramped tip load with background damping (the shipped
/// cantilever case, 30 ms).
const std::string kCantilever = R"(
[run]
duration = 0.03
output_interval = 0.001
gravity = [0.0, 0.0, 0.0]
global_damping = 900.0
[integrator]
rtol = 1e-5
[materials.resin]
density = 1200.0
youngs_modulus = 7.9e9
poisson_ratio = 0.3
bond_damping = 0.1
[[fibers]]
material = "resin"
radius = 1e-3
start = [0.0, 0.0, 0.0]
end = [0.1, 0.0, 0.0]
elements = 20
clamp = "start"
[[loads]]
fiber = 0
at = "end"
force = [0.0, -0.6205, 0.0]
ramp = 0.02
)";

SimulationResult run(const std::string& method, const std::string& linear_solver,
                     const std::string& options = "",
                     const std::string& text = test::kFallingFibers) {
  register_petsc_linear_solver();
  // imex solves for the bonds in every step (its soft-bond steps on these beds would otherwise
  // be explicit, with no linear solve to test).
  std::vector<std::string> overrides = {"integrator.method=" + method,
                                        "integrator.linear_solver=" + linear_solver,
                                        "integrator.implicit_bonds=\"always\""};
  if (!options.empty()) overrides.push_back("integrator.petsc.options=\"" + options + "\"");
  const CaseSpec spec = parse_case(text, "case.toml", overrides);
  BuiltModel model = build_model(spec);
  return simulate(spec, model);
}

/// Largest difference of the fiber-tip columns between two runs over the largest tip coordinate.
double tip_difference(const SimulationResult& a, const SimulationResult& b) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t c = 1; c < a.columns.size(); ++c) {
    if (a.columns[c].find(".tip.") == std::string::npos) continue;
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      diff = std::max(diff, std::abs(a.rows[k][c] - b.rows[k][c]));
      scale = std::max(scale, std::abs(a.rows[k][c]));
    }
  }
  return diff / scale;
}

class PetscMethods : public testing::TestWithParam<std::string> {};

TEST_P(PetscMethods, FollowTheKluRunToTheTolerance) {
  const std::string method = GetParam();
  const SimulationResult klu = run(method, "klu", "", kCantilever);
  const SimulationResult petsc = run(method, "petsc", "", kCantilever);
  ASSERT_FALSE(klu.failed) << klu.error;
  ASSERT_FALSE(petsc.failed) << petsc.error;
  ASSERT_EQ(petsc.rows.size(), klu.rows.size());
  const double d = tip_difference(klu, petsc);
  std::printf("%s: tips differ by %.3g; %lld Krylov iterations in %lld Newton iterations\n",
              method.c_str(), d, static_cast<long long>(petsc.stats.linear_iterations),
              static_cast<long long>(petsc.stats.newton_iterations));
  EXPECT_EQ(klu.stats.linear_iterations, 0);
  EXPECT_GT(petsc.stats.linear_iterations, 0);
  if (method == "imex") {
    // Exact solves: the same Newton iterates, to round-off.
    EXPECT_LT(d, 1e-9);
    EXPECT_EQ(petsc.stats.linear_iterations, petsc.stats.newton_iterations);
  } else {
    // Inexact Newton directions change the iterates within the tolerance (rtol = 1e-5; measured
    // 3e-6 to 3.5e-5).
    EXPECT_LT(d, 2e-4);
  }
}

TEST(PetscBed, CollidingFibersRunWithEveryMethod) {
  for (const std::string method : {"imex", "cvode"}) {
    const SimulationResult r = run(method, "petsc");
    ASSERT_FALSE(r.failed) << method << ": " << r.error;
    EXPECT_GT(r.stats.linear_iterations, 0) << method;
    EXPECT_LT(r.max_energy_imbalance, 0.05) << method;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, PetscMethods, testing::Values("imex", "cvode", "ida", "arkode"));

TEST(PetscFailures, ALinearSolverThatCannotConvergeStopsTheRunWithACheckpoint) {
  // Two unpreconditioned GMRES iterations cannot solve the Newton system: imex halves the step
  // six times, then stops, naming the linear solver.
  const SimulationResult r = run("imex", "petsc", "-pc_type none -ksp_max_it 2");
  ASSERT_TRUE(r.failed);
  EXPECT_NE(r.error.find("did not converge in the linear solver"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("DIVERGED_ITS"), std::string::npos) << r.error;
  EXPECT_EQ(r.checkpoint.reason, "failed");
  EXPECT_GE(r.stats.linear_failures, 7) << "the first try and six halvings";
}

TEST(PetscFailures, BadOptionsAreRefusedNamingTheKey) {
  try {
    run("cvode", "petsc", "-ksp_type no_such_method");
    FAIL() << "an unknown KSP type was accepted";
  } catch (const std::exception& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("integrator.petsc.options"), std::string::npos) << message;
    EXPECT_NE(message.find("no_such_method"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace fiberdem
