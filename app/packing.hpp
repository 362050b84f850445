#pragma once
/// `fiberdem pack CASE`: makes a settled bed from the case's [packing] table (README, Packing).
///
/// 1. Insertion: [packing] count straight fibers of diameter d_f and overall length AR d_f (caps
///    included) by random sequential addition (fiber_placement.hpp) into the container (radius
///    container_radius) between the floor z = 0 and z = height, uniform random centres and
///    directions, overlaps up to max_overlap radii; seeded by [run] seed: the same seed gives
///    the same packing, bit for bit, with the same thread count (contact sums are ordered, so
///    also across thread counts).
/// 2. Settling under [run] gravity (along -z), with the case's integrator and the fibers' own
///    E_b and friction, plus a mass-proportional background damping settle_damping (1/s; the
///    run itself has none unless [run] global_damping says so).
/// 3. With plate_mass > 0, the source plate (a rigid plate of that mass, moving along z only) is
///    laid on the highest point of the bed and settles with it, the same way.
/// Each stage ends at rest, checked every check_interval of simulated time:
///    kinetic energy < rest_kinetic_fraction * M g d_f   (M: the mass that moves), and
///    |net vertical force on all moving bodies| < rest_force_tolerance * M g,
/// i.e. the supports (floor, container wall and, for the fibers, the plate's weight) carry the
/// weight within the tolerance. The floor alone carries less than the weight when the container
/// wall's friction holds part of it (the Janssen effect); the report gives the shares. A stage
/// that is not at rest after max_time fails with the numbers, and the unsettled state is kept.
/// Progress (stage, simulated time, kinetic energy and its target, the force balance, wall
/// time and an ETA from the kinetic energy's decay) goes to `progress`.

#include <iosfwd>
#include <stdexcept>

#include "app/case_spec.hpp"
#include "app/packing_file.hpp"

namespace fiberdem {

/// A stage did not come to rest within max_time (or its integrator failed); `packing` holds the
/// state reached.
struct PackingError : std::runtime_error {
  PackingError(const std::string& what, Packing reached)
      : std::runtime_error(what), packing(std::move(reached)) {}
  Packing packing;
};

/// What a packing is made from, for the file's "inputs" and the check of a run that starts
/// from one: [packing], the fiber and wall materials, gravity, seed, the integrator.
nlohmann::json packing_inputs(const CaseSpec& spec);

/// The part of packing_inputs that check_packing_inputs compares (no material names, no
/// integrator): two cases with equal values can share a packing.
nlohmann::json checked_packing_inputs(const CaseSpec& spec);

/// Throws PackingError (not at rest, solver failure) or std::runtime_error (placement failed:
/// the insertion region is too small for count fibers).
Packing make_packing(const CaseSpec& spec, std::ostream* progress);

/// Checks that a packing file was made from the case's inputs (packing_inputs) and throws
/// std::runtime_error naming the file and the first key that differs.
void check_packing_inputs(const Packing& packing, const CaseSpec& spec, const std::string& file);

}  // namespace fiberdem
