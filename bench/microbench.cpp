/// Micro-benchmarks of the hot paths: bond force evaluation and the Jacobian fill (coloured
/// finite differences and analytic), per body, for fiber beds of growing size.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "app/model_builder.hpp"
#include "bench/colliding_bed.hpp"
#include "integrators/analytic_jacobian.hpp"
#include "integrators/block_jacobian.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "model/fiber_builder.hpp"

namespace {

/// Three draws, last component first (sequenced: a call's argument order is the compiler's).
template <class Distribution, class Rng>
fiberdem::Vec3 noise_vector(Distribution& noise, Rng& rng) {
  const double z = noise(rng), y = noise(rng), x = noise(rng);
  return fiberdem::Vec3(x, y, z);
}

using namespace fiberdem;

/// `fibers` straight fibers of 10 elements each, slightly perturbed from rest.
DemSystem make_bed(int fibers, State& perturbed) {
  DemSystem sys;
  for (int f = 0; f < fibers; ++f) {
    FiberGeometry g;
    g.start = Vec3(0.01 * f, 0.0, 0.0);
    g.end = g.start + Vec3(0.0, 0.0, 0.02);
    g.radius = 5e-4;
    g.elements = 10;
    add_fiber(sys, g, {1200.0, 1e9, 0.3, 0.1});
  }
  perturbed = sys.initial_state();
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1e-5);
  for (auto& x : perturbed.x) x += noise_vector(noise, rng);
  return sys;
}

void BM_ImplicitForces(benchmark::State& st) {
  State s;
  DemSystem sys = make_bed(static_cast<int>(st.range(0)), s);
  Forces f;
  for (auto _ : st) {
    sys.implicit_forces(0.0, s, f);
    benchmark::DoNotOptimize(f.force.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long>(sys.body_count()));
}
BENCHMARK(BM_ImplicitForces)->Arg(10)->Arg(100)->Arg(1000);

void BM_JacobianFill(benchmark::State& st) {
  State s;
  DemSystem sys = make_bed(static_cast<int>(st.range(0)), s);
  RigidBodyOde ode(sys);
  BlockJacobian jac(sys.body_count(), sys.implicit_coupling());
  std::vector<double> y(ode.size()), f0(ode.size()), values(jac.nonzeros()),
      typical(ode.size(), 1e-3);
  ode.pack(s, y.data());
  ode.rhs(0.0, y.data(), f0.data(), false);
  auto rhs = [&](const double* yy, double* ff) { ode.rhs(0.0, yy, ff, false); };
  for (auto _ : st) {
    jac.fill(rhs, y.data(), f0.data(), typical, values.data());
    benchmark::DoNotOptimize(values.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long>(sys.body_count()));
}
BENCHMARK(BM_JacobianFill)->Arg(10)->Arg(100)->Arg(1000);

void BM_AnalyticJacobianFill(benchmark::State& st) {
  State s;
  DemSystem sys = make_bed(static_cast<int>(st.range(0)), s);
  RigidBodyOde ode(sys);
  BlockJacobian jac(sys.body_count(), sys.implicit_coupling());
  AnalyticJacobian analytic(ode, jac);
  std::vector<double> y(ode.size()), values(jac.nonzeros());
  ode.pack(s, y.data());
  for (auto _ : st) {
    analytic.fill(0.0, y.data(), values.data());
    benchmark::DoNotOptimize(values.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long>(sys.body_count()));
}
BENCHMARK(BM_AnalyticJacobianFill)->Arg(10)->Arg(100)->Arg(1000);

/// The Jacobian as SundialsIntegrator::jacobian computes it, on the 2100-body bed of issue #7
/// (bench/colliding_bed.hpp: 300 fibers x 7 elements, E_b = 1e7 Pa), jittered and moving.
/// range(0): 0 finite differences (base rhs + 12 x colours rhs), 1 analytic with the
/// AnalyticJacobian built per call (as the integrator does), 2 analytic reusing it.
/// range(1): bond_damping (the bench case has 0; 0.1 exercises the damping terms).
void BM_BedJacobian(benchmark::State& st) {
  CaseSpec spec = colliding_bed_case("cvode", 1e7, 2e-3);
  for (auto& [name, m] : spec.materials) m.bond_damping = 0.1 * static_cast<double>(st.range(1));
  BuiltModel model = build_model(spec);
  DemSystem& sys = *model.system;
  State s = sys.initial_state();
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += 1e-5 * noise_vector(noise, rng);
    s.q[i] = unit(turned(s.q[i], 1e-2 * noise_vector(noise, rng)));
    s.w[i] = noise_vector(noise, rng);
  }
  RigidBodyOde ode(sys);
  BlockJacobian jac(sys.body_count(), sys.implicit_coupling());
  std::vector<double> y(ode.size()), f0(ode.size()), values(jac.nonzeros()),
      typical(ode.size(), 1e-3);
  ode.pack(s, y.data());
  AnalyticJacobian reused(ode, jac);
  auto rhs = [&](const double* yy, double* ff) { ode.rhs(0.0, yy, ff, false); };
  for (auto _ : st) {
    switch (st.range(0)) {
      case 0:
        rhs(y.data(), f0.data());
        jac.fill(rhs, y.data(), f0.data(), typical, values.data());
        break;
      case 1: {
        AnalyticJacobian analytic(ode, jac);
        analytic.fill(0.0, y.data(), values.data());
        break;
      }
      default:
        reused.fill(0.0, y.data(), values.data());
    }
    benchmark::DoNotOptimize(values.data());
  }
  st.counters["bodies"] = static_cast<double>(sys.body_count());
  st.counters["colours"] = jac.colours();
}
BENCHMARK(BM_BedJacobian)
    ->ArgNames({"method", "damped"})
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
