#pragma once
/// Verification of contacts on fibers, where bond stiffness and element count must not change
/// what a contact dissipates or where it pushes:
///
/// - fiber_flat_drop: a straight multi-element fiber dropped exactly flat on a rigid plane
///   rebounds with the input restitution at every bond modulus and element count;
/// - fiber_resting_on_plane: a stiff fiber lying on a plane under gravity carries its weight
///   and comes to rest;
/// - parallel_elements: two elements meeting side by side, parallel or tilted by up to 1e-3
///   rad, rebound with the input restitution and without spurious spin;
/// - short_element_fiber_at_rest: a fiber of elements shorter than its diameter (whose
///   elements two apart overlap in the rest shape) stays at rest.
///
/// Every run is a CaseSpec through build_model() and simulate(), the path of `fiberdem run`.
/// Grids: `moduli` are bond moduli E_b (Pa), `elements` element counts, `params` the tilt angles
/// (rad) of parallel_elements; {1} or {0} where a benchmark has no such parameter.

#include <vector>

#include "verification/benchmark.hpp"

namespace fiberdem::verification {

/// fiber_flat_drop, fiber_resting_on_plane, parallel_elements, short_element_fiber_at_rest,
/// with their full and quick matrices.
std::vector<Benchmark> fiber_contact_benchmarks();

}  // namespace fiberdem::verification
