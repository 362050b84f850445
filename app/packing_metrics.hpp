#pragma once
/// The packing report (README, Packing): solid fraction in the core of the bed, bed height H_0,
/// fiber tilt from the horizontal, contacts per fiber, and how the weight is carried.
///
/// - phi (packing.phi): solid volume fraction inside the core, the cylinder r <= R - 2 d_f
///   (R the container radius, d_f the fiber diameter) between z = floor + 2 d_f and
///   z = floor + H_0 - 2 d_f: two diameters from the wall, the floor and the free surface, where
///   the wall's ordering of the fibers is weakest. Measured by testing the points of a cubic
///   lattice of spacing d_f / 8 (offset by half a spacing) for lying inside any element capsule
///   (the element's cylinder with its two caps; the caps of neighbouring elements overlap inside
///   the fiber, which the point test counts once). When the core is empty (a bed thinner than
///   4 d_f) phi is the bulk value. Also reported: phi_bulk = V_f / (pi R^2 H_0), the fraction of
///   the whole bed (paper's Eq. 4).
/// - H_0 (packing.H0): the distance from the floor to the source plate's face, or without a
///   plate to the highest point of any fiber.
/// - theta: the angle of each fiber's end-to-end chord (start cap centre to end cap centre) from
///   the horizontal, in degrees, 0 to 90; mean, standard deviation and a histogram in 10 degree
///   bins.
/// - contacts per fiber: fiber-fiber touching points (contact_forces) counted for both fibers,
///   over the number of fibers (a fiber pair that touches at two points counts twice); also the
///   number of distinct touching fiber pairs times two over the fibers (the coordination
///   number Z), and the touching points with the floor, the container and the plate.
/// - support: the floor's normal force, the container's vertical friction force and the plate's
///   (none at rest on top), against the weight of the fibers and the plate.

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "app/model_builder.hpp"
#include "contact/contact_shapes.hpp"

namespace fiberdem {

/// A vertical cylinder about the z axis, for the lattice count.
struct CoreRegion {
  double radius = 0.0;
  double z_min = 0.0, z_max = 0.0;
};

struct WorldCapsule {
  Vec3 a, b;  ///< axis end points, m
  double radius = 0.0;
};

/// Solid fraction of the union of the capsules inside the region, from a cubic lattice of the
/// given spacing (points at half-integer multiples of it); 0 for an empty region.
double lattice_packing_fraction(const std::vector<WorldCapsule>& capsules, const CoreRegion& region,
                                double spacing);

/// Element capsules of all fibers of the model at state s.
std::vector<WorldCapsule> element_capsules(const DemSystem& sys, const State& s);

/// The packing report of a bed model (bed_case.hpp) at state s, time t.
nlohmann::json packing_report(const BuiltModel& model, const State& s, double t,
                              double container_radius, double floor_z,
                              std::optional<double> plate_z);

}  // namespace fiberdem
