#pragma once
/// What takes part in contacts: the shape of each body (fiber element, sphere, plate), the static
/// walls, and the poses of the bodies' shapes at one state (Capsule), which the narrow phase and
/// its pre-tests read.

#include <cmath>
#include <cstddef>
#include <vector>

#include "contact/contact_geometry.hpp"
#include "model/state.hpp"

namespace fiberdem {

struct ContactShape {
  enum class Kind { element, sphere, plate };
  Kind kind = Kind::element;
  double radius = 0.0;          ///< element or sphere radius, m
  double half_length = 0.0;     ///< element: half the cylinder length, m
  Vec3 normal = Vec3::UnitZ();  ///< plate: unit world normal (two-sided: bodies on either side)
  int material = 0;             ///< index into the material list
  int fiber = -1;               ///< element: fiber index
  int element = -1;             ///< element: index along the fiber
  /// element: the axis midpoint sits at x + R (0, 0, centre_offset), m. Non-zero for a fiber's
  /// end elements, whose body origin is the centre of mass including the end cap.
  double centre_offset = 0.0;
};

struct ContactWall {
  enum class Kind { plane, cylinder };
  Kind kind = Kind::plane;
  Plane plane{Vec3::Zero(), Vec3::UnitZ()};             ///< normal points to where bodies are
  Cylinder cylinder{Vec3::Zero(), Vec3::UnitZ(), 1.0};  ///< contact on the inside
  int material = 0;
};

/// Radius of a sphere about the body origin that holds the shape, m (a plate: 0).
inline double bounding_radius(const ContactShape& c) {
  return c.kind == ContactShape::Kind::element
             ? c.radius + c.half_length + std::abs(c.centre_offset)
             : c.radius;
}

/// Reach of the shape from the body origin along a rotation (the lever arm of its farthest
/// axis point), m.
inline double axis_reach(const ContactShape& c) {
  return c.half_length + std::abs(c.centre_offset);
}

/// A body's shape at one state, on one cache line: axis midpoint x (a sphere's centre, a plate's
/// point), half axis (zero unless an element), radius, and half length (< 0: not an element).
/// The element's cap centres are x -/+ axis.
struct alignas(64) Capsule {
  Vec3 x;
  Vec3 axis;
  double radius;
  double half_length;
};

/// capsules[first ... last) of state s (capsules sized s.size() by the caller).
inline void fill_capsules(const std::vector<ContactShape>& shapes, const State& s,
                          std::vector<Capsule>& capsules, std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    const ContactShape& c = shapes[i];
    Capsule& k = capsules[i];
    k.x = s.x[i];
    k.radius = c.radius;
    if (c.kind == ContactShape::Kind::element) {
      const Quat q = s.q[i].normalized();
      k.x = s.x[i] + q * Vec3(0.0, 0.0, c.centre_offset);
      k.axis = q * Vec3(0.0, 0.0, c.half_length);
      k.half_length = c.half_length;
    } else {
      k.axis = Vec3::Zero();
      k.half_length = -1.0;
    }
  }
}

/// The element of capsule k as the narrow phase takes it.
inline SpheroCylinder element_of(const Capsule& k) {
  return {k.x - k.axis, k.x + k.axis, k.radius};
}

}  // namespace fiberdem
