#pragma once
/// Narrow-phase contact geometry of the body pairs fiberdem knows: what touches, where, how deep,
/// and the equivalent radius the Hertz law needs. Pure functions of the shapes' current poses.
///
/// Conventions (all SI, world frame):
/// - Every function is named after its pair "a_b" and takes (A, B) in that order; the normal
///   points from A to B, so the force on B is +F n for a repulsive F.
/// - A contact exists only for a strictly positive overlap; otherwise the result is empty.
/// - Walls (planes, cylinders) are always body A. For them `point_on_a` lies on the wall surface.
/// - Elements and spheres are convex; an element is a sphero-cylinder (a capsule) whose axis runs
///   from `start` to `end`, the centres of its end caps.
///
/// Equivalent radius R* (1/R* = sum of the principal-curvature means of the two surfaces):
/// - element-element: the two capsules touch like two spheres of their radii, whatever the
///   crossing angle, R* = r_a r_b / (r_a + r_b) (= r/2 for equal fibers). Two crossed cylinders of
///   equal radius give exactly this (Johnson 1985, 4.2); side by side (parallel) the real contact
///   is a line and stiffer than this point-contact law says.
/// - element-plane: R* = r. sphere-plane: R* = R.
/// - sphere-element: 1/R* = 1/R + 1/r. sphere-sphere: 1/R* = 1/R_a + 1/R_b.
/// - element or sphere (radius r) inside a cylinder wall of radius R_c: the concave wall makes the
///   contact elliptical; we use the geometric mean of the principal relative radii,
///   R* = sqrt(R' R''), 1/R' = 1/r - 1/R_c, R'' = r, i.e. R* = r sqrt(R_c / (R_c - r)) (-> r for
///   R_c >> r).

#include <array>
#include <optional>

#include "model/so3.hpp"

namespace fiberdem {

struct ContactGeometry {
  Vec3 normal;                    ///< unit, from A to B
  double overlap = 0.0;           ///< delta > 0, m
  Vec3 point;                     ///< contact point: middle of the overlap along the normal, m
  Vec3 point_on_a;                ///< A's axis/centre point (wall: surface point) the normal joins
  Vec3 point_on_b;                ///< B's axis/centre point; point = point_on_b - (r_b - delta/2) n
  double curvature_radius = 0.0;  ///< R*, m (see the table above)
};

/// A sphero-cylinder element: axis [start, end] (m), radius (m) > 0. start == end is a sphere.
struct SpheroCylinder {
  Vec3 start;
  Vec3 end;
  double radius = 0.0;
};

struct Sphere {
  Vec3 centre;
  double radius = 0.0;  ///< m
};

/// Half-space wall: the solid is on the side opposite `normal`; bodies live where
/// (x - point) . normal > 0.
struct Plane {
  Vec3 point;
  Vec3 normal;  ///< unit
};

/// Infinite cylinder wall; bodies live inside (radial distance < radius). The bodies touching it
/// must be thinner than it (r < radius).
struct Cylinder {
  Vec3 point;           ///< any point on the axis, m
  Vec3 axis;            ///< unit
  double radius = 0.0;  ///< m
};

/// Signed distance of x from the plane, m (> 0 on the free side).
double signed_distance(const Plane& plane, const Vec3& x);

/// Two elements, closest points of the axes (closest_points_segments): overlap r_a + r_b - d.
/// When the axes intersect (d = 0) the normal is axis_a x axis_b (or any perpendicular of axis_a
/// when they are also parallel): swapping A and B flips it, as it should. This is the single
/// contact of two crossing elements; element_element_contacts() adds the near-parallel ones.
std::optional<ContactGeometry> element_element_contact(const SpheroCylinder& a,
                                                       const SpheroCylinder& b);

// --- contacts of an element: continuous in the configuration ----------------------------------
//
// The closest points of an element and a wall (or of two elements) jump from one end of the
// element to the other when it turns through parallel: a flat-lying element has its whole axis
// at one depth. A single contact point there makes the torque jump by F l / 2, and the
// shallower end carries nothing even when it overlaps. So a pair touches at up to three
// points, each with a share of the pair's law (a share s scales the Hertz and Mindlin
// stiffnesses and the damping mass by s, so each point keeps the pair's restitution):
//
// - element and wall (plane, plate, inside of a cylinder): one point per end cap, the cap's
//   sphere (radius r, centre at the axis end) against the wall. A plane's depth is linear and a
//   cylinder's radial distance convex along the axis, so the caps are always the deepest
//   points. With the cap overlaps d_deep >= d_shallow and w = clamp(d_shallow / d_deep, 0, 1):
//   the deeper cap carries 1 - w/2 and the shallower w/2. A flat element (w = 1) is carried
//   half by each cap, so in total it feels the law of one sphere of radius r and the element's
//   mass, as a midpoint contact would, without a torque; an element standing on one end
//   (w = 0) feels the full Hertz law of its cap; in between the shares move continuously.
// - two elements: the closest-point contact (share 1 - w) and the two ends of the overlap
//   interval (share w/2 each). The interval is the part of A's axis onto which B's axis
//   projects (an end of A when the projection misses A); at each of its ends, A's axis point
//   against B's axis gives an overlap d_k, and w = clamp(min(d_0, d_1) / d_closest, 0, 1).
//   Parallel side by side (w = 1) the pair touches at both ends of the interval; crossing at a
//   steep angle the interval ends are out of reach (w = 0) and only the closest points touch;
//   perpendicular, the interval shrinks to the closest point and the two halves make one whole.
//
// The shares are functions of the overlaps, so the force is continuous but, where the shares
// change (tilting away from flat or parallel), not exactly the gradient of the sum of share x
// Hertz energy. Flat, parallel and single-point contacts are conservative. (Side by side,
// cylinders make a line contact, stiffer than any point law; we keep the Hertz point law of the
// sphero-cylinder's radius, as Guo et al. (2013) and bonded-sphere fibers do, and spread it
// continuously.)

/// One contact point of a pair: its geometry, its share of the pair's law, and its slot, which
/// identifies it from step to step (its Mindlin history persists by slot).
struct ContactPoint {
  ContactGeometry geometry;
  double share = 1.0;  ///< in (0, 1]
  int slot = 0;        ///< element-wall: 0 start cap, 1 end cap; element-element: 0 closest,
                       ///< 1 and 2 the interval ends; sphere pairs: 0
};

inline constexpr int max_contact_points = 3;

/// The touching points of one pair (count <= max_contact_points, shares summing to 1).
struct ContactPoints {
  std::array<ContactPoint, max_contact_points> point;
  int count = 0;
  /// m, count 0: a lower bound on the gap between the surfaces that the narrow phase found on
  /// the way (0 where it found none), which spares the step limit a gap of its own
  double separation = 0.0;
  void add(const ContactGeometry& g, double share, int slot) { point[count++] = {g, share, slot}; }
};

/// Plane and element: one point per overlapping end cap (see above).
ContactPoints plane_element_contacts(const Plane& plane, const SpheroCylinder& b);
/// Inside of a cylinder wall and element: one point per overlapping end cap (see above).
ContactPoints cylinder_element_contacts(const Cylinder& wall, const SpheroCylinder& b);
/// Two elements: closest points and the ends of the overlap interval (see above).
ContactPoints element_element_contacts(const SpheroCylinder& a, const SpheroCylinder& b);

std::optional<ContactGeometry> plane_sphere_contact(const Plane& plane, const Sphere& b);
std::optional<ContactGeometry> cylinder_sphere_contact(const Cylinder& wall, const Sphere& b);
/// Sphere and element: centre against the closest axis point.
std::optional<ContactGeometry> sphere_element_contact(const Sphere& a, const SpheroCylinder& b);
/// Coincident centres get the normal +x (any direction is as good).
std::optional<ContactGeometry> sphere_sphere_contact(const Sphere& a, const Sphere& b);

}  // namespace fiberdem
