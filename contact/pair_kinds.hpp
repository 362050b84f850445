#pragma once
/// The kinds of contact pair, and for each kind the two functions every user of a pair shares:
/// - the narrow phase: the touching points of the pair at a state (contact_geometry.hpp), what
///   the forces, the records and the step limit of touching pairs are made of;
/// - the gap function: a lower bound on the pair's gap from the bounding spheres, with the
///   closing speed, which decides what enters the Verlet list (gap < skin);
/// - the surface gap: the gap between the shapes themselves, from the narrow phase's poses, with
///   a bound on its closing speed, which limits the step of a pair that is not touching yet
///   (ContactModel::step_limit).
///
/// A pair is ordered (A, B) so that its kind is one of PairKind: a wall or a plate is always A,
/// a sphere comes before an element, and two spheres or two elements are in body order. The
/// normal points from A to B.

#include <cstdint>
#include <vector>

#include "contact/contact_shapes.hpp"

namespace fiberdem {

enum class PairKind : std::uint8_t {
  element_element,
  sphere_element,
  sphere_sphere,
  plate_element,
  plate_sphere,
  plane_element,  ///< a fixed plane wall
  plane_sphere,
  cylinder_element,  ///< the inside of a cylinder wall
  cylinder_sphere,
};
inline constexpr int pair_kind_count = 9;

/// One candidate pair: body indices, a < 0 for wall -1 - a.
struct ContactPair {
  int a = 0;
  int b = 0;
  PairKind kind = PairKind::element_element;
};

/// The pair of bodies i and j (particles, or i a plate and j a particle), ordered as above.
ContactPair body_pair(const std::vector<ContactShape>& shapes, int i, int j);
/// The pair of wall w and particle body i.
ContactPair wall_pair(const std::vector<ContactWall>& walls, int w,
                      const std::vector<ContactShape>& shapes, int i);

/// What the pair functions read.
struct PairContext {
  const std::vector<ContactShape>& shapes;
  const std::vector<ContactWall>& walls;
  const std::vector<double>& bounds;  ///< bounding_radius() of each shape, m
};

/// Bounding-sphere gap of a pair (m; < 0 where the bounding spheres overlap) and the speed at
/// which it closes (m/s, > 0 closing).
struct PairGap {
  double gap = 0.0;
  double closing = 0.0;
};

/// A rough R* of pair p for a Hertz time before it touches, m: the particle's radius against a
/// wall or plate, half the smaller radius of two particles.
double rough_curvature_radius(const PairContext& c, const ContactPair& p);

/// The pair-kind table: name, narrow phase and gap function of each PairKind.
struct PairKindEntry {
  const char* name;  ///< "element-element", ...
  /// Touching points at state s, whose poses are `capsules` (fill_capsules of s).
  ContactPoints (*touching)(const PairContext& c, const ContactPair& p, const State& s,
                            const std::vector<Capsule>& capsules);
  /// Gap and closing speed at state s (positions and velocities).
  PairGap (*gap)(const PairContext& c, const ContactPair& p, const State& s);
  /// Surface gap at state s, whose poses are `capsules`: the distance between the shapes'
  /// surfaces (exact; >= gap(), and negative only where they touch), and a bound on the speed
  /// at which it closes: the normal speed of the body origins along the gap's normal plus, for
  /// each element, its spin times its axis reach (no axis point moves faster than that relative
  /// to the origin). Element ends against walls and plates: the largest closing speed of the two
  /// cap centres, exactly.
  PairGap (*surface_gap)(const PairContext& c, const ContactPair& p, const State& s,
                         const std::vector<Capsule>& capsules);
};
extern const PairKindEntry pair_kinds[pair_kind_count];

inline const PairKindEntry& pair_kind(PairKind k) {
  return pair_kinds[static_cast<int>(k)];
}
inline ContactPoints touching_points(const PairContext& c, const ContactPair& p, const State& s,
                                     const std::vector<Capsule>& capsules) {
  return pair_kind(p.kind).touching(c, p, s, capsules);
}
inline PairGap pair_gap(const PairContext& c, const ContactPair& p, const State& s) {
  return pair_kind(p.kind).gap(c, p, s);
}
inline PairGap surface_gap(const PairContext& c, const ContactPair& p, const State& s,
                           const std::vector<Capsule>& capsules) {
  return pair_kind(p.kind).surface_gap(c, p, s, capsules);
}

}  // namespace fiberdem
