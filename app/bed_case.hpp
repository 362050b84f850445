#pragma once
/// The scene of a packed bed, built from a Packing (app/packing_file.hpp) and the case: the
/// fibers at their rest geometry, the receiver plate (the floor, fixed), the container wall, the
/// source plate (when the packing has one) and, for an impact run, the ball above it. The
/// bodies then take the packing's state and the contacts its history (apply_packing), so a run
/// that starts from a settled packing starts at rest.
///
/// Names: the receiver floor is [[planes]] "receiver" (normal +z at floor_z), the source plate
/// [[planes]] "source" (normal -z, with mass), the container [[cylinders]] "container".

#include "app/case_spec.hpp"
#include "app/model_builder.hpp"
#include "app/packing_file.hpp"

namespace fiberdem {

/// Material of the floor, container and plate ([packing] wall_material, default the fibers').
std::string wall_material(const PackingSpec& p);

/// `spec` with [[fibers]], [[planes]], [[cylinders]] (and, with_ball, the [impact] ball as
/// [[spheres]] 0) made from the packing. Fiber material: [packing] material.
CaseSpec bed_case(const CaseSpec& spec, const Packing& packing, bool with_ball);

/// Sets the bodies of a model built from bed_case() to the packing's states (fibers that carry
/// states, and the plate) and restores the contact history, with its times shifted so that the
/// end of the packing is t = 0.
void apply_packing(const Packing& packing, BuiltModel& model);

/// Packing body numbering (fibers element by element, then the plate) -> model body.
std::vector<int> packing_to_model_bodies(const Packing& packing, const BuiltModel& model);

/// The packing's record of a model state: element states, plate height and velocity, and the
/// contact history renumbered to packing bodies, times relative to t_end.
void store_state(const BuiltModel& model, const State& s, double t_end, Packing& packing);

}  // namespace fiberdem
