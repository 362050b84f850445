// The fiber-local structure of imex's implicit solve: DemSystem evaluates one fiber's implicit
// forces alone (implicit_forces_of), BondNewtonMatrix solves one fiber's rows alone
// (independent_runs, solve_run), and imex iterates each fiber only until its own correction
// passes, with the result of iterating the whole system together.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "falling_fibers.hpp"
#include "forwarding_system.hpp"
#include "integrators/bond_newton_matrix.hpp"
#include "integrators/integrator.hpp"
#include "model/dem_system.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

/// Three fibers (one clamped at its start, one single-element, one free) with bond damping,
/// background damping, gravity and a dead load on the free fiber's tip, bent and moving.
struct Scene {
  DemSystem sys;
  State state;
};

Scene make_scene() {
  Scene sc;
  FiberMaterial m;
  m.density = 1000.0;
  m.bond_modulus = 1e7;
  m.bond_damping = 0.2;
  FiberGeometry clamped;
  clamped.end = Vec3(0.02, 0.0, 0.1);
  clamped.radius = 0.004;
  clamped.elements = 6;
  clamped.clamp = FiberClamp::start;
  add_fiber(sc.sys, clamped, m);
  FiberGeometry single;
  single.start = Vec3(0.1, 0.0, 0.0);
  single.end = Vec3(0.1, 0.02, 0.0);
  single.radius = 0.004;
  single.elements = 1;
  add_fiber(sc.sys, single, m);
  FiberGeometry free;
  free.start = Vec3(-0.1, 0.0, 0.0);
  free.end = Vec3(-0.1, 0.08, 0.03);
  free.radius = 0.004;
  free.elements = 5;
  add_fiber(sc.sys, free, m);
  sc.sys.set_gravity(Vec3(0, 0, -9.81));
  sc.sys.set_global_damping(0.3);
  DeadLoad load;
  load.body = sc.sys.fibers()[2].tip_body();
  load.anchor = Vec3(0.001, 0.0, 0.002);
  load.force = Vec3(0.02, -0.01, 0.03);
  load.moment = Vec3(0.0, 1e-4, 0.0);
  load.ramp = 1.0;
  sc.sys.add_load(load);
  std::mt19937 rng(31);
  sc.state = sc.sys.initial_state();
  for (std::size_t i = 0; i < sc.state.size(); ++i) {
    sc.state.x[i] += test::random_vec(rng, 5e-4);
    sc.state.q[i] = test::rotate_world(sc.state.q[i], test::random_rotation_vector(rng, 0.1));
    sc.state.v[i] = test::random_vec(rng, 0.3);
    sc.state.w[i] = test::random_vec(rng, 10.0);
  }
  return sc;
}

TEST(FiberRuns, AFibersForcesAloneAreTheWholeEvaluations) {
  Scene sc = make_scene();
  Forces all;
  sc.sys.implicit_forces(0.4, sc.state, all);
  const BondNewtonMatrix matrix(sc.sys);
  const auto& runs = matrix.independent_runs();
  ASSERT_EQ(runs.size(), sc.sys.fibers().size());
  Forces parts;
  parts.reset(sc.state.size());
  for (Vec3& f : parts.force) f = Vec3::Constant(7.0);  // overwritten within each run
  ForcePowers sum;
  for (std::size_t g = 0; g < runs.size(); ++g) {
    const FiberRecord& fiber = sc.sys.fibers()[g];
    EXPECT_EQ(runs[g].first, static_cast<std::size_t>(fiber.first_body));
    EXPECT_EQ(runs[g].second, static_cast<std::size_t>(fiber.first_body + fiber.elements));
    ForcePowers p;
    ASSERT_TRUE(sc.sys.implicit_forces_of(0.4, sc.state, runs[g].first, runs[g].second, parts, p));
    // Outside the run nothing changed yet.
    for (std::size_t i = runs[g].second; i < sc.state.size(); ++i)
      EXPECT_EQ(parts.force[i], Vec3::Constant(7.0)) << i;
    sum.dissipation += p.dissipation;
    sum.bond_dissipation += p.bond_dissipation;
    sum.external += p.external;
  }
  for (std::size_t i = 0; i < sc.state.size(); ++i) {
    EXPECT_EQ(parts.force[i], all.force[i]) << i;  // bit for bit: the same sums in bond order
    EXPECT_EQ(parts.torque[i], all.torque[i]) << i;
  }
  EXPECT_GT(all.bond_dissipation_power, 0.0);
  EXPECT_NEAR(sum.bond_dissipation, all.bond_dissipation_power, 1e-14 * all.bond_dissipation_power);
  EXPECT_NEAR(sum.dissipation, all.dissipation_power, 1e-14 * all.dissipation_power);
  EXPECT_NEAR(sum.external, all.external_power, 1e-14 * std::abs(all.external_power));
}

// The bonds of a bed come fiber after fiber, and a fiber's forces alone read its bonds as one
// interval of bond indices; bonds added in any other order take the general path, with the
// same sums in bond order.
TEST(FiberRuns, AFibersForcesAloneDoNotDependOnTheOrderTheBondsWereAdded) {
  Scene sc = make_scene();
  DemSystem shuffled;
  for (std::size_t i = 0; i < sc.state.size(); ++i) {
    const BodyInertia& in = sc.sys.inertia()[i];
    shuffled.add_body(in, sc.sys.initial_state().x[i], sc.sys.initial_state().q[i]);
    shuffled.set_motion(static_cast<int>(i), in.motion, in.axis);
  }
  std::vector<BondLink> bonds = sc.sys.bonds();
  ASSERT_GE(bonds.size(), 3u);
  std::reverse(bonds.begin(), bonds.end());
  for (const BondLink& b : bonds) shuffled.add_bond(b);
  shuffled.set_gravity(sc.sys.gravity());
  shuffled.set_global_damping(0.3);  // (as make_scene)
  for (const DeadLoad& load : sc.sys.loads()) shuffled.add_load(load);
  const BondNewtonMatrix matrix(sc.sys);
  Forces all, in_order, reversed;
  shuffled.implicit_forces(0.4, sc.state, all);
  in_order.reset(sc.state.size()), reversed.reset(sc.state.size());
  for (const auto& [first, last] : matrix.independent_runs()) {
    ForcePowers p, q;
    ASSERT_TRUE(shuffled.implicit_forces_of(0.4, sc.state, first, last, reversed, p));
    ASSERT_TRUE(sc.sys.implicit_forces_of(0.4, sc.state, first, last, in_order, q));
    EXPECT_NEAR(p.bond_dissipation, q.bond_dissipation, 1e-14 * std::abs(q.bond_dissipation));
  }
  for (std::size_t i = 0; i < sc.state.size(); ++i) {
    EXPECT_EQ(reversed.force[i], all.force[i]) << i;  // bit for bit: the same sums in bond order
    EXPECT_EQ(reversed.torque[i], all.torque[i]) << i;
    // the same forces as the bonds in their first order, up to the order of the sums
    EXPECT_LT((reversed.force[i] - in_order.force[i]).norm(), 1e-12 * in_order.force[i].norm())
        << i;
    EXPECT_LT((reversed.torque[i] - in_order.torque[i]).norm(), 1e-12 * in_order.torque[i].norm())
        << i;
  }
}

TEST(FiberRuns, ARunSolvesAloneAsInTheWholeSystem) {
  Scene sc = make_scene();
  BondNewtonMatrix matrix(sc.sys);
  matrix.linearise(0.4, sc.state);
  matrix.factorise(sc.state, 0.5e-4, 0.25e-8);
  std::mt19937 rng(32);
  std::vector<double> b(6 * sc.state.size());
  for (double& x : b) x = test::uniform(rng, -1.0, 1.0);
  std::vector<double> whole = b;
  matrix.solve(whole);
  for (const auto& [first, last] : matrix.independent_runs()) {
    std::vector<double> part = b;
    matrix.solve_run(part, first, last);
    for (std::size_t k = 0; k < part.size(); ++k) {
      if (k >= 6 * first && k < 6 * last)
        EXPECT_NEAR(part[k], whole[k], 1e-14 * (1.0 + std::abs(whole[k]))) << k;
      else
        EXPECT_EQ(part[k], b[k]) << k;  // untouched
    }
  }
}

// One fiber's linearisation alone (implicit_linearisation_of) holds the blocks of the whole
// system's in its rows, summed per block to the same numbers; and a matrix that relinearises
// one fiber alone (relinearise_run) after that fiber moved solves as one relinearised whole.
TEST(FiberRuns, AFibersLinearisationAloneIsTheWholes) {
  Scene sc = make_scene();
  std::vector<LinearisationBlock> all, part;
  ASSERT_TRUE(sc.sys.implicit_linearisation(0.4, sc.state, all));
  const BondNewtonMatrix matrix(sc.sys);
  std::size_t covered = 0;
  for (const auto& [first, last] : matrix.independent_runs()) {
    ASSERT_TRUE(sc.sys.implicit_linearisation_of(0.4, sc.state, first, last, part));
    std::vector<LinearisationBlock> expected;
    for (const LinearisationBlock& b : all)
      if (b.row >= first && b.row < last) expected.push_back(b);
    ASSERT_EQ(part.size(), expected.size());
    for (std::size_t k = 0; k < part.size(); ++k) {
      EXPECT_EQ(part[k].row, expected[k].row);
      EXPECT_EQ(part[k].col, expected[k].col);
      EXPECT_EQ(part[k].stiffness, expected[k].stiffness) << k;
      EXPECT_EQ(part[k].damping, expected[k].damping) << k;
      EXPECT_TRUE(part[k].col >= first && part[k].col < last);
    }
    covered += part.size();
  }
  EXPECT_EQ(covered, all.size());
}

TEST(FiberRuns, ARunRelinearisedAloneSolvesAsTheWholeRelinearised) {
  Scene sc = make_scene();
  const double c_damping = 0.5e-4, c_stiffness = 0.25e-8;
  BondNewtonMatrix alone(sc.sys), whole(sc.sys);
  alone.linearise(0.4, sc.state);
  alone.factorise(sc.state, c_damping, c_stiffness);
  // The free fiber (the last run) bends and turns; the others stay.
  const auto [first, last] = alone.independent_runs().back();
  State moved = sc.state;
  std::mt19937 rng(33);
  for (std::size_t i = first; i < last; ++i) {
    moved.x[i] += test::random_vec(rng, 1e-3);
    moved.q[i] = test::rotate_world(moved.q[i], test::random_rotation_vector(rng, 0.3));
    moved.w[i] = test::random_vec(rng, 20.0);
  }
  ASSERT_TRUE(alone.relinearise_run(0.4, moved, first, last, c_damping, c_stiffness));
  EXPECT_EQ(alone.run_linearisations(), 1);
  EXPECT_EQ(alone.linearisations(), 1);
  whole.linearise(0.4, moved);
  whole.factorise(moved, c_damping, c_stiffness);
  std::vector<double> b(6 * sc.state.size());
  for (double& x : b) x = test::uniform(rng, -1.0, 1.0);
  std::vector<double> x_alone = b, x_whole = b;
  alone.solve(x_alone);
  whole.solve(x_whole);
  for (std::size_t k = 0; k < b.size(); ++k)
    EXPECT_EQ(x_alone[k], x_whole[k]) << k;  // the same blocks, the same LU
  // Before the relinearisation the moved fiber's rows differ: the test sees the change.
  BondNewtonMatrix stale(sc.sys);
  stale.linearise(0.4, sc.state);
  stale.factorise(moved, c_damping, c_stiffness);
  std::vector<double> x_stale = b;
  stale.solve(x_stale);
  double largest = 0.0;
  for (std::size_t k = 6 * first; k < 6 * last; ++k)
    largest = std::max(largest, std::abs(x_stale[k] - x_whole[k]));
  EXPECT_GT(largest, 1e-9);
}

// Kept factorisations (imex's step ladder): one selected again solves as it did when it was
// formed; one too old, one forgotten, or one never formed is not selected.
TEST(FiberRuns, AKeptFactorisationSolvesAsWhenItWasFormed) {
  Scene sc = make_scene();
  BondNewtonMatrix matrix(sc.sys), fresh(sc.sys);
  matrix.keep_factorisations(3, std::size_t{1} << 30);
  matrix.linearise(0.4, sc.state);
  fresh.linearise(0.4, sc.state);
  const double h1 = 1e-4, h2 = 0.9e-4, h3 = 0.81e-4;
  std::mt19937 rng(34);
  std::vector<double> b(6 * sc.state.size());
  for (double& x : b) x = test::uniform(rng, -1.0, 1.0);
  const auto solved = [&](const BondNewtonMatrix& m) {
    std::vector<double> x = b;
    m.solve(x);
    return x;
  };
  fresh.factorise(sc.state, 0.5 * h1, 0.25 * h1 * h1);
  const std::vector<double> at_h1 = solved(fresh);
  matrix.factorise(sc.state, 0.5 * h1, 0.25 * h1 * h1, h1, 10);
  matrix.factorise(sc.state, 0.5 * h2, 0.25 * h2 * h2, h2, 11);
  matrix.factorise(sc.state, 0.5 * h3, 0.25 * h3 * h3, h3, 12);
  EXPECT_NE(solved(matrix), at_h1);
  EXPECT_FALSE(matrix.select_factorisation(0.5e-4, 0));  // never formed
  EXPECT_FALSE(matrix.select_factorisation(h1, 11));     // formed at 10: too old
  ASSERT_TRUE(matrix.select_factorisation(h1, 10));
  EXPECT_EQ(solved(matrix), at_h1);  // bit for bit
  ASSERT_TRUE(matrix.select_factorisation(h3, 0));
  ASSERT_TRUE(matrix.select_factorisation(h1, 0));
  EXPECT_EQ(solved(matrix), at_h1);
  // Three kept: a fourth step drops the least recently used (h2).
  matrix.factorise(sc.state, 0.5 * 0.7e-4, 0.25 * 0.49e-8, 0.7e-4, 13);
  EXPECT_FALSE(matrix.select_factorisation(h2, 0));
  EXPECT_TRUE(matrix.select_factorisation(h3, 0));
  matrix.forget_factorisations();
  EXPECT_TRUE(matrix.select_factorisation(h3, 0));  // the current one stays
  EXPECT_FALSE(matrix.select_factorisation(h1, 0));
}

/// Forwards everything to a DemSystem but implicit_forces_of: imex then iterates all bodies
/// together, as one run.
class WithoutRuns final : public test::ForwardingSystem {
 public:
  using ForwardingSystem::ForwardingSystem;
  bool implicit_forces_of(double, const State&, std::size_t, std::size_t, Forces&,
                          ForcePowers&) const override {
    return false;
  }
};

/// The falling fibers at E_b = 1e10 Pa under imex with every step implicit, for `duration` s.
CaseSpec stiff_falling_fibers(const std::string& duration) {
  return parse_case(test::kFallingFibers, "falling.toml",
                    {"materials.fiber.bond_modulus=1e10", "integrator.method=\"imex\"",
                     "integrator.implicit_bonds=\"always\"", "run.duration=" + duration});
}

/// The end of an imex run: its state and statistics.
struct ImexRun {
  State state;
  SolverStats stats;
};

/// The largest distance between the bodies' positions in a and b, as a fraction of the falling
/// fibers' length (8 mm).
double position_distance(const State& a, const State& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a.x[i] - b.x[i]).norm());
  return worst / 8e-3;
}

// Three stiff fibers (E_b = 1e10 Pa) thrown into a cylinder: imex iterating fiber by fiber
// reaches the state of imex iterating all bodies together, to the Newton tolerance, with fewer
// fiber iterations: both as close to the converged solution (a run to rtol 1e-9). Each run is
// built afresh (the contact history lives in the model).
TEST(FiberRuns, ImexIteratingFiberByFiberMatchesIteratingAllTogether) {
  const CaseSpec spec = stiff_falling_fibers("0.006");
  auto run = [&](bool by_fiber, double rtol = 0.0) {
    CaseSpec c = spec;
    if (rtol > 0.0) c.integrator.rtol = rtol;
    BuiltModel model = build_model(c);
    DemSystem& sys = *model.system;
    WithoutRuns together(sys);
    MechanicalSystem& system = by_fiber ? static_cast<MechanicalSystem&>(sys) : together;
    auto integrator = make_integrator(model.integrator, system, sys.initial_state());
    integrator->advance_to(0.006);
    return ImexRun{integrator->state(), integrator->stats()};
  };
  const ImexRun fibers = run(true), all = run(false), converged = run(false, 1e-9);
  const double apart = position_distance(fibers.state, all.state);
  const double off_fibers = position_distance(fibers.state, converged.state);
  const double off_all = position_distance(all.state, converged.state);
  std::printf(
      "fiber by fiber: %lld fiber iterations in %lld sweeps; together: %lld sweeps of "
      "3 fibers; positions differ by %.3g of the fiber length, and from the converged ones by "
      "%.3g and %.3g\n",
      static_cast<long long>(fibers.stats.newton_run_iterations),
      static_cast<long long>(fibers.stats.newton_iterations),
      static_cast<long long>(all.stats.newton_iterations), apart, off_fibers, off_all);
  EXPECT_EQ(fibers.stats.steps, all.stats.steps);
  EXPECT_LT(off_fibers, 5e-6);  // (the Newton tolerance's level: 2e-7 to 7e-7 seen)
  EXPECT_LT(off_all, 5e-6);
  EXPECT_GT(apart, 0.0) << "fibers that stop iterating early cannot give the same bits";
  EXPECT_LT(fibers.stats.newton_run_iterations, 3 * all.stats.newton_iterations);
  EXPECT_EQ(all.stats.newton_run_iterations, all.stats.newton_iterations);
}

/// The falling fibers with the second fiber (bodies [first, last)) a hundred times stiffer from
/// t_jump on: its implicit forces and their linearisation scaled together, so that the Newton
/// matrix formed before t_jump is a hundred times too soft for it after. by_fiber false: no
/// forces of a range alone (imex then iterates all bodies together, as WithoutRuns).
class StiffensAt final : public test::ForwardingSystem {
 public:
  StiffensAt(DemSystem& s, std::size_t first, std::size_t last, double t_jump, bool by_fiber)
      : ForwardingSystem(s), first_(first), last_(last), t_jump_(t_jump), by_fiber_(by_fiber) {}
  void implicit_forces(double t, const State& s, Forces& out) const override {
    ForwardingSystem::implicit_forces(t, s, out);
    scale(t, out, 0, out.force.size());
  }
  bool implicit_forces_of(double t, const State& s, std::size_t first, std::size_t last,
                          Forces& out, ForcePowers& powers) const override {
    if (!by_fiber_ || !ForwardingSystem::implicit_forces_of(t, s, first, last, out, powers))
      return false;
    scale(t, out, first, last);
    return true;
  }
  bool implicit_linearisation(double t, const State& s,
                              std::vector<LinearisationBlock>& out) const override {
    if (!ForwardingSystem::implicit_linearisation(t, s, out)) return false;
    scale(t, out);
    return true;
  }
  bool implicit_linearisation_of(double t, const State& s, std::size_t first, std::size_t last,
                                 std::vector<LinearisationBlock>& out) const override {
    if (!ForwardingSystem::implicit_linearisation_of(t, s, first, last, out)) return false;
    scale(t, out);
    return true;
  }

 private:
  double factor(double t) const { return t >= t_jump_ ? 100.0 : 1.0; }
  bool inside(std::size_t i) const { return i >= first_ && i < last_; }
  void scale(double t, Forces& f, std::size_t first, std::size_t last) const {
    for (std::size_t i = std::max(first, first_); i < std::min(last, last_); ++i)
      f.force[i] *= factor(t), f.torque[i] *= factor(t);
  }
  void scale(double t, std::vector<LinearisationBlock>& blocks) const {
    for (LinearisationBlock& b : blocks)
      if (inside(b.row)) b.stiffness *= factor(t), b.damping *= factor(t);
  }
  std::size_t first_, last_;
  double t_jump_;
  bool by_fiber_;
};

// A Newton failure on a kept factorisation that has grown stale in one fiber relinearises that
// fiber alone and retries it (the other fibers keep their solution, the kept factorisations
// stay): no relinearisation of the whole system, no shorter step, and a state as close to the
// converged solution (a run to rtol 1e-9) as that of a run that relinearises everything
// (iterating all bodies together). (Compared with the converged solution, not with each other:
// the two runs each stop within the Newton tolerance, a few 1e-6 of the length here, and agree
// more closely than that only where round-off happens to keep them together: a change of
// round-off alone moved them 2e-8 m apart, twice the 1e-6 of the length this test once asked.)
TEST(FiberRuns, ANewtonFailureRelinearisesOnlyTheFiberThatFailed) {
  const CaseSpec spec = stiff_falling_fibers("0.003");
  constexpr double t_jump = 1e-3, t_end = 3e-3;
  auto run = [&](bool by_fiber, double rtol) {
    CaseSpec c = spec;
    c.integrator.rtol = rtol;
    BuiltModel model = build_model(c);
    DemSystem& sys = *model.system;
    const FiberRecord& second = sys.fibers()[1];
    StiffensAt system(sys, static_cast<std::size_t>(second.first_body),
                      static_cast<std::size_t>(second.first_body + second.elements), t_jump,
                      by_fiber);
    auto integrator = make_integrator(model.integrator, system, sys.initial_state());
    integrator->advance_to(t_end);
    return ImexRun{integrator->state(), integrator->stats()};
  };
  const double rtol = spec.integrator.rtol;
  const ImexRun fibers = run(true, rtol), all = run(false, rtol), converged = run(false, 1e-9);
  const auto error = [&](const ImexRun& r) { return position_distance(r.state, converged.state); };
  std::printf(
      "fiber by fiber: %lld Newton failures, %lld whole and %lld single-fiber "
      "relinearisations, %lld failed steps; together: %lld failures, %lld relinearisations; "
      "off the converged positions by %.3g and %.3g of the fiber length\n",
      static_cast<long long>(fibers.stats.newton_failures),
      static_cast<long long>(fibers.stats.jacobian_evaluations),
      static_cast<long long>(fibers.stats.run_linearisations),
      static_cast<long long>(fibers.stats.failed_steps),
      static_cast<long long>(all.stats.newton_failures),
      static_cast<long long>(all.stats.jacobian_evaluations), error(fibers), error(all));
  EXPECT_GE(fibers.stats.newton_failures, 1);       // the stale matrix fails at the jump
  EXPECT_EQ(fibers.stats.jacobian_evaluations, 1);  // the first step's only
  EXPECT_GE(fibers.stats.run_linearisations, 1);
  EXPECT_EQ(fibers.stats.failed_steps, 0);
  EXPECT_GE(all.stats.jacobian_evaluations, 2);  // together: the whole system again
  // (both at the Newton tolerance's level: 3e-6 to 7e-6 seen, as round-off and the rate
  // estimate moved them; a retry from a diverged iterate is orders of magnitude off)
  EXPECT_LT(error(fibers), 2e-5);
  EXPECT_LT(error(all), 2e-5);
}

}  // namespace
}  // namespace fiberdem
