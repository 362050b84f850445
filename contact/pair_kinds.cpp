#include "pair_kinds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

/// Where two elements cannot touch, so the closest points need not be computed: the gap
/// between their surfaces that shows it (> 0, a lower bound), else 0. Three conservative
/// rejections, each with a margin (1e-9 relative, 1e-12 of the coordinates) far above the
/// rounding of either side: the bounding spheres, |d| > h_a + h_b + r_a + r_b; separating axes
/// along d = x_b - x_a, where the axes' projections leave a gap
/// |d| - (|axis_a.d| + |axis_b.d|) / |d| > r_a + r_b, and along n = axis_a x axis_b, where they
/// leave |d.n| / |n| > r_a + r_b (each way the axes are farther apart than r_a + r_b).
/// element_element_contacts() then finds a contact exactly when the closest axis points are
/// closer than r_a + r_b.
double elements_apart(const Capsule& a, const Capsule& b) {
  const double touch = a.radius + b.radius;
  const double margin = 1e-12 * (a.x.cwiseAbs().maxCoeff() + b.x.cwiseAbs().maxCoeff());
  const double reach = (a.half_length + b.half_length + touch) * (1.0 + 1e-9) + margin;
  const Vec3 d = b.x - a.x;
  const double d2 = d.squaredNorm();
  if (d2 > reach * reach) return std::sqrt(d2) - (a.half_length + b.half_length + touch);
  const double dist = std::sqrt(d2);
  const double projected = std::abs(a.axis.dot(d)) + std::abs(b.axis.dot(d));
  const double gap_limit = touch * (1.0 + 1e-9) + 1e-9 * (a.half_length + b.half_length) + margin;
  if (d2 - projected > gap_limit * dist) return (d2 - projected) / dist - touch;
  const Vec3 n = a.axis.cross(b.axis);  // both axes project to a point on n
  const double dn = d.dot(n);
  const double n2 = n.squaredNorm();
  if (dn * dn > gap_limit * gap_limit * n2) return std::abs(dn) / std::sqrt(n2) - touch;
  return 0.0;
}

// --- narrow phase, per kind --------------------------------------------------------------------

ContactPoints element_element(const PairContext&, const ContactPair& p, const State&,
                              const std::vector<Capsule>& k) {
  const double apart = elements_apart(k[p.a], k[p.b]);
  if (apart > 0.0) return {{}, 0, apart};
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

// --- surface gaps: the shapes themselves, from the capsules --------------------------------------

/// Spin of body i times the reach of its axis from the origin: what an axis point may move
/// faster than the origin, m/s (spheres: 0, their surface turns in place).
double spin_reach(const PairContext& c, const State& s, int i) {
  const ContactShape& shape = c.shapes[static_cast<std::size_t>(i)];
  return shape.kind == Kind::element ? s.w[i].norm() * axis_reach(shape) : 0.0;
}

/// Points x_a of A and x_b of B at `distance`, surfaces `touch` apart at contact: the gap and
/// the closing-speed bound along x_b - x_a.
PairGap between_points(const PairContext& c, const ContactPair& p, const State& s, const Vec3& x_a,
                       const Vec3& x_b, double distance, double touch) {
  const Vec3 d = x_b - x_a;
  const Vec3 dv = s.v[p.b] - s.v[p.a];
  const double normal = distance > 0.0 ? -dv.dot(d / distance) : dv.norm();
  return {distance - touch, normal + spin_reach(c, s, p.a) + spin_reach(c, s, p.b)};
}

PairGap element_element_gap(const PairContext& c, const ContactPair& p, const State& s,
                            const std::vector<Capsule>& k) {
  const Capsule &a = k[p.a], &b = k[p.b];
  const SegmentClosestPoints cp =
      closest_points_segments(a.x - a.axis, a.x + a.axis, b.x - b.axis, b.x + b.axis);
  return between_points(c, p, s, cp.point_p, cp.point_q, cp.distance, a.radius + b.radius);
}

PairGap sphere_element_gap(const PairContext& c, const ContactPair& p, const State& s,
                           const std::vector<Capsule>& k) {
  const Capsule &a = k[p.a], &b = k[p.b];
  const Vec3 x_b =
      b.x - b.axis + closest_parameter_on_segment(a.x, b.x - b.axis, b.x + b.axis) * (2.0 * b.axis);
  return between_points(c, p, s, a.x, x_b, (x_b - a.x).norm(), a.radius + b.radius);
}

PairGap sphere_sphere_gap(const PairContext& c, const ContactPair& p, const State& s,
                          const std::vector<Capsule>&) {
  return particles_gap(c, p, s);  // (the bounding spheres are the spheres)
}

/// An element's two cap centres against a flat or curved wall that moves at wall_velocity (a
/// plate's; static walls: zero): `height(x)` is a cap centre's distance from the wall along
/// `normal(x)`, the wall's normal towards the body there.
template <class Height, class Normal>
PairGap element_caps_gap(const State& s, int i, const Capsule& k, const Vec3& wall_velocity,
                         Height&& height, Normal&& normal) {
  PairGap g{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const double side : {-1.0, 1.0}) {
    const Vec3 cap = k.x + side * k.axis;
    const Vec3 velocity = s.v[i] + s.w[i].cross(cap - s.x[i]) - wall_velocity;
    g.gap = std::min(g.gap, height(cap) - k.radius);
    g.closing = std::max(g.closing, -velocity.dot(normal(cap)));
  }
  return g;
}

/// An element's caps against a plane moving at wall_velocity.
PairGap plane_caps_gap(const State& s, int i, const Capsule& k, const Plane& plane,
                       const Vec3& wall_velocity) {
  return element_caps_gap(
      s, i, k, wall_velocity, [&](const Vec3& x) { return signed_distance(plane, x); },
      [&](const Vec3&) { return plane.normal; });
}

PairGap plate_element_gap(const PairContext& c, const ContactPair& p, const State& s,
                          const std::vector<Capsule>& k) {
  return plane_caps_gap(s, p.b, k[p.b], plate_plane(c, p, s), s.v[p.a]);
}

PairGap plate_sphere_gap(const PairContext& c, const ContactPair& p, const State& s,
                         const std::vector<Capsule>&) {
  return plate_gap(c, p, s);
}

PairGap plane_element_gap(const PairContext& c, const ContactPair& p, const State& s,
                          const std::vector<Capsule>& k) {
  return plane_caps_gap(s, p.b, k[p.b], wall_of(c, p).plane, Vec3::Zero());
}

PairGap plane_sphere_gap(const PairContext& c, const ContactPair& p, const State& s,
                         const std::vector<Capsule>&) {
  return plane_gap(c, p, s);
}

PairGap cylinder_element_gap(const PairContext& c, const ContactPair& p, const State& s,
                             const std::vector<Capsule>& k) {
  const Cylinder& cyl = wall_of(c, p).cylinder;
  const auto offset = [&](const Vec3& x) {
    const Vec3 d = x - cyl.point;
    return Vec3(d - d.dot(cyl.axis) * cyl.axis);
  };
  return element_caps_gap(
      s, p.b, k[p.b], Vec3::Zero(), [&](const Vec3& x) { return cyl.radius - offset(x).norm(); },
      [&](const Vec3& x) {
        const Vec3 r = offset(x);
        const double n = r.norm();
        return n > 0.0 ? Vec3(-r / n) : Vec3::Zero();
      });
}

PairGap cylinder_sphere_gap(const PairContext& c, const ContactPair& p, const State& s,
                            const std::vector<Capsule>&) {
  return cylinder_gap(c, p, s);
}

}  // namespace

// In PairKind order.
const PairKindEntry pair_kinds[pair_kind_count] = {
    {"element-element", element_element, particles_gap, element_element_gap},
    {"sphere-element", sphere_element, particles_gap, sphere_element_gap},
    {"sphere-sphere", sphere_sphere, particles_gap, sphere_sphere_gap},
    {"plate-element", plate_element, plate_gap, plate_element_gap},
    {"plate-sphere", plate_sphere, plate_gap, plate_sphere_gap},
    {"plane-element", plane_element, plane_gap, plane_element_gap},
    {"plane-sphere", plane_sphere, plane_gap, plane_sphere_gap},
    {"cylinder-element", cylinder_element, cylinder_gap, cylinder_element_gap},
    {"cylinder-sphere", cylinder_sphere, cylinder_gap, cylinder_sphere_gap},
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
