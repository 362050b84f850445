#include "pair_kinds.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "contact/closest_points.hpp"

namespace fiberdem {

namespace {

using Kind = ContactShape::Kind;

ContactPoints single(const std::optional<ContactGeometry>& g) {
  ContactPoints points;
  if (g) points.add(*g, 1.0, 0);
  return points;
}

/// True where two elements cannot touch, so the closest points need not be computed. Three
/// conservative rejections, each with a margin (1e-9 relative, 1e-12 of the coordinates) far
/// above the rounding of either side: the bounding spheres, |d| > h_a + h_b + r_a + r_b;
/// separating axes along d = x_b - x_a, where the axes' projections leave a gap
/// |d| - (|axis_a.d| + |axis_b.d|) / |d| > r_a + r_b, and along n = axis_a x axis_b, where they
/// leave |d.n| / |n| > r_a + r_b (each way the axes are farther apart than r_a + r_b).
/// element_element_contacts() then finds a contact exactly when the closest axis points are
/// closer than r_a + r_b.
bool elements_apart(const Capsule& a, const Capsule& b) {
  const double touch = a.radius + b.radius;
  const double margin = 1e-12 * (a.x.cwiseAbs().maxCoeff() + b.x.cwiseAbs().maxCoeff());
  const double reach = (a.half_length + b.half_length + touch) * (1.0 + 1e-9) + margin;
  const Vec3 d = b.x - a.x;
  const double d2 = d.squaredNorm();
  if (d2 > reach * reach) return true;
  const double dist = std::sqrt(d2);
  const double projected = std::abs(a.axis.dot(d)) + std::abs(b.axis.dot(d));
  const double gap_limit = touch * (1.0 + 1e-9) + 1e-9 * (a.half_length + b.half_length) + margin;
  if (d2 - projected > gap_limit * dist) return true;
  const Vec3 n = a.axis.cross(b.axis);  // both axes project to a point on n
  const double dn = d.dot(n);
  return dn * dn > gap_limit * gap_limit * n.squaredNorm();
}

// --- narrow phase, per kind --------------------------------------------------------------------

ContactPoints element_element(const PairContext&, const ContactPair& p, const State&,
                              const std::vector<Capsule>& k) {
  if (elements_apart(k[p.a], k[p.b])) return {};
  return element_element_contacts(element_of(k[p.a]), element_of(k[p.b]));
}

ContactPoints sphere_element(const PairContext& c, const ContactPair& p, const State& s,
                             const std::vector<Capsule>& k) {
  return single(sphere_element_contact(Sphere{s.x[p.a], c.shapes[p.a].radius}, element_of(k[p.b])));
}

ContactPoints sphere_sphere(const PairContext& c, const ContactPair& p, const State& s,
                            const std::vector<Capsule>&) {
  return single(sphere_sphere_contact(Sphere{s.x[p.a], c.shapes[p.a].radius},
                                      Sphere{s.x[p.b], c.shapes[p.b].radius}));
}

/// A plate is two-sided (a load cell is pressed from above and below): the contact normal points
/// to the side the other body's centre is on.
Plane plate_plane(const PairContext& c, const ContactPair& p, const State& s) {
  const Vec3& normal = c.shapes[p.a].normal;
  const double side = normal.dot(s.x[p.b] - s.x[p.a]) >= 0.0 ? 1.0 : -1.0;
  return Plane{s.x[p.a], side * normal};
}

ContactPoints plate_element(const PairContext& c, const ContactPair& p, const State& s,
                            const std::vector<Capsule>& k) {
  return plane_element_contacts(plate_plane(c, p, s), element_of(k[p.b]));
}

ContactPoints plate_sphere(const PairContext& c, const ContactPair& p, const State& s,
                           const std::vector<Capsule>&) {
  return single(plane_sphere_contact(plate_plane(c, p, s), Sphere{s.x[p.b], c.shapes[p.b].radius}));
}

const ContactWall& wall_of(const PairContext& c, const ContactPair& p) {
  return c.walls[static_cast<std::size_t>(-1 - p.a)];
}

ContactPoints plane_element(const PairContext& c, const ContactPair& p, const State&,
                            const std::vector<Capsule>& k) {
  return plane_element_contacts(wall_of(c, p).plane, element_of(k[p.b]));
}

ContactPoints plane_sphere(const PairContext& c, const ContactPair& p, const State& s,
                           const std::vector<Capsule>&) {
  return single(plane_sphere_contact(wall_of(c, p).plane, Sphere{s.x[p.b], c.shapes[p.b].radius}));
}

ContactPoints cylinder_element(const PairContext& c, const ContactPair& p, const State&,
                               const std::vector<Capsule>& k) {
  return cylinder_element_contacts(wall_of(c, p).cylinder, element_of(k[p.b]));
}

ContactPoints cylinder_sphere(const PairContext& c, const ContactPair& p, const State& s,
                              const std::vector<Capsule>&) {
  return single(
      cylinder_sphere_contact(wall_of(c, p).cylinder, Sphere{s.x[p.b], c.shapes[p.b].radius}));
}

// --- gap functions: bounding spheres about the body origins ------------------------------------

PairGap particles_gap(const PairContext& c, const ContactPair& p, const State& s) {
  const Vec3 d = s.x[p.b] - s.x[p.a];
  const Vec3 dv = s.v[p.b] - s.v[p.a];
  const double dist = d.norm();
  return {dist - c.bounds[p.a] - c.bounds[p.b], dist > 0.0 ? -dv.dot(d / dist) : dv.norm()};
}

PairGap plate_gap(const PairContext& c, const ContactPair& p, const State& s) {
  const Vec3 d = s.x[p.b] - s.x[p.a];
  const Vec3 dv = s.v[p.b] - s.v[p.a];
  const Vec3 n = (c.shapes[p.a].normal.dot(d) >= 0.0 ? 1.0 : -1.0) * c.shapes[p.a].normal;
  return {n.dot(d) - c.bounds[p.b], -dv.dot(n)};
}

PairGap plane_gap(const PairContext& c, const ContactPair& p, const State& s) {
  const Plane& plane = wall_of(c, p).plane;
  return {plane.normal.dot(s.x[p.b] - plane.point) - c.bounds[p.b], -s.v[p.b].dot(plane.normal)};
}

PairGap cylinder_gap(const PairContext& c, const ContactPair& p, const State& s) {
  const Cylinder& cyl = wall_of(c, p).cylinder;
  const Vec3 vb = s.v[p.b];
  const Vec3 d = s.x[p.b] - cyl.point;
  const Vec3 radial = d - d.dot(cyl.axis) * cyl.axis;
  const double r = radial.norm();
  return {cyl.radius - r - c.bounds[p.b], r > 0.0 ? vb.dot(radial / r) : vb.norm()};
}

}  // namespace

// In PairKind order.
const PairKindEntry pair_kinds[pair_kind_count] = {
    {"element-element", element_element, particles_gap},
    {"sphere-element", sphere_element, particles_gap},
    {"sphere-sphere", sphere_sphere, particles_gap},
    {"plate-element", plate_element, plate_gap},
    {"plate-sphere", plate_sphere, plate_gap},
    {"plane-element", plane_element, plane_gap},
    {"plane-sphere", plane_sphere, plane_gap},
    {"cylinder-element", cylinder_element, cylinder_gap},
    {"cylinder-sphere", cylinder_sphere, cylinder_gap},
};

double rough_curvature_radius(const PairContext& c, const ContactPair& p) {
  const double rb = c.shapes[p.b].radius;
  switch (p.kind) {
    case PairKind::element_element:
    case PairKind::sphere_element:
    case PairKind::sphere_sphere:
      return 0.5 * std::min(c.shapes[p.a].radius, rb);
    default:
      return rb;
  }
}

ContactPair body_pair(const std::vector<ContactShape>& shapes, int i, int j) {
  const Kind ki = shapes[i].kind, kj = shapes[j].kind;
  if (kj == Kind::plate) return body_pair(shapes, j, i);
  if (ki == Kind::plate)
    return {i, j, kj == Kind::element ? PairKind::plate_element : PairKind::plate_sphere};
  if (ki != kj)  // a sphere before an element
    return ki == Kind::sphere ? ContactPair{i, j, PairKind::sphere_element}
                              : ContactPair{j, i, PairKind::sphere_element};
  const PairKind kind = ki == Kind::element ? PairKind::element_element : PairKind::sphere_sphere;
  return i < j ? ContactPair{i, j, kind} : ContactPair{j, i, kind};
}

ContactPair wall_pair(const std::vector<ContactWall>& walls, int w,
                      const std::vector<ContactShape>& shapes, int i) {
  const bool element = shapes[i].kind == Kind::element;
  const bool plane = walls[static_cast<std::size_t>(w)].kind == ContactWall::Kind::plane;
  const PairKind kind = plane ? (element ? PairKind::plane_element : PairKind::plane_sphere)
                              : (element ? PairKind::cylinder_element : PairKind::cylinder_sphere);
  return {-1 - w, i, kind};
}

}  // namespace fiberdem
