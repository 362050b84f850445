#pragma once
/// The contact verification benchmarks: single impacts (sphere on a plane, sphere on sphere,
/// sphero-cylinder elements on a plane and on each other), restitution over two decades of impact
/// speed, oblique impact with friction (Chung & Ooi 2011, test 4), energy conservation in an
/// elastic chain of spheres, and the agreement of the four integration methods on the same
/// impact. References: Hertz (Johnson 1985, ch. 11), the restitution of the damped law, and
/// rigid-body impulse theory and Maw, Barber & Fawcett (1976) for oblique impact.
///
/// Every run is built as a CaseSpec in code and goes through build_model() and simulate(), the
/// path of `fiberdem run`. Measurements come from the time series and an on_output probe that
/// asks the run's own ContactModel for the force (target_normal_forces for planes, add_forces
/// for body pairs) and the positions for the overlap.
///
/// Grids: `methods` are the integration methods; `params` select the benchmark's cases (see each
/// benchmark's note in the report: case indices, impact speeds or angles); `moduli` is {1} except
/// for `restitution`, where it lists the impact speeds (m/s); `elements` is {1} except for
/// `sphere_chain_energy`, where it is the number of spheres in the chain (without the striker).
/// The report's E_b column shows the Young's modulus of the moving body's material.

#include <vector>

#include "verification/benchmark.hpp"

namespace fiberdem::verification {

/// sphere_plane_hertz, sphere_sphere_hertz, restitution, oblique_impact, spherocylinder_drop,
/// sphere_chain_energy, methods_agree; with their full and quick matrices, in report order.
std::vector<Benchmark> contact_benchmarks();

}  // namespace fiberdem::verification
