#include "contact_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "closest_points.hpp"

namespace fiberdem {

namespace {

/// Two convex bodies with axis points x_a, x_b and radii r_a, r_b (a sphere's axis point is its
/// centre). `fallback_normal` is used when x_a == x_b.
std::optional<ContactGeometry> convex_pair(const Vec3& x_a, double r_a, const Vec3& x_b, double r_b,
                                           const Vec3& fallback_normal) {
  const Vec3 d = x_b - x_a;
  const double dist = d.norm();
  const double overlap = r_a + r_b - dist;
  if (!(overlap > 0.0)) return std::nullopt;
  ContactGeometry g;
  g.normal = dist > 1e-12 * (r_a + r_b) ? Vec3(d / dist) : fallback_normal;
  g.overlap = overlap;
  g.point_on_a = x_a;
  g.point_on_b = x_b;
  g.point = x_b - (r_b - 0.5 * overlap) * g.normal;
  g.curvature_radius = r_a * r_b / (r_a + r_b);
  return g;
}

/// Body B (axis point x_b, radius r) against a wall; n from the wall to B, surface point on the
/// wall, overlap > 0 checked by the caller.
ContactGeometry wall_pair(const Vec3& n, double overlap, const Vec3& surface, const Vec3& x_b,
                          double r, double curvature_radius) {
  ContactGeometry g;
  g.normal = n;
  g.overlap = overlap;
  g.point_on_a = surface;
  g.point_on_b = x_b;
  g.point = x_b - (r - 0.5 * overlap) * n;
  g.curvature_radius = curvature_radius;
  return g;
}

/// R* of a body of radius r inside a cylinder of radius R_c (see the header).
double concave_cylinder_radius(double r, double R_c) {
  return r * std::sqrt(R_c / (R_c - r));
}

/// Radial vector of x from the cylinder axis.
Vec3 radial(const Cylinder& c, const Vec3& x) {
  const Vec3 rel = x - c.point;
  return rel - rel.dot(c.axis) * c.axis;
}

std::optional<ContactGeometry> cylinder_point_contact(const Cylinder& wall, const Vec3& x,
                                                      const Vec3& rho, double r,
                                                      const Vec3& fallback_out) {
  const double rho_len = rho.norm();
  const double overlap = rho_len + r - wall.radius;
  if (!(overlap > 0.0)) return std::nullopt;
  const Vec3 out = rho_len > 0.0 ? Vec3(rho / rho_len) : fallback_out;  // axis -> wall
  const Vec3 surface = x - rho + wall.radius * out;
  return wall_pair(-out, overlap, surface, x, r, concave_cylinder_radius(r, wall.radius));
}

}  // namespace

double signed_distance(const Plane& plane, const Vec3& x) {
  return (x - plane.point).dot(plane.normal);
}

std::optional<ContactGeometry> element_element_contact(const SpheroCylinder& a,
                                                       const SpheroCylinder& b) {
  const SegmentClosestPoints cp = closest_points_segments(a.start, a.end, b.start, b.end);
  if (!(cp.distance < a.radius + b.radius)) return std::nullopt;
  const Vec3 da = a.end - a.start;
  const Vec3 db = b.end - b.start;
  const Vec3 cross = da.cross(db);
  const Vec3 fallback = cross.norm() > 1e-12 * da.norm() * db.norm() ? Vec3(cross.normalized())
                                                                     : any_perpendicular(da);
  return convex_pair(cp.point_p, a.radius, cp.point_q, b.radius, fallback);
}

namespace {

/// The two caps of an element against a wall, from their geometries (empty: not touching):
/// shares 1 - w/2 (deeper) and w/2 (shallower), w = clamp(d_shallow / d_deep, 0, 1).
ContactPoints cap_contacts(const std::optional<ContactGeometry>& start,
                           const std::optional<ContactGeometry>& end) {
  ContactPoints points;
  if (!start && !end) return points;
  if (!start || !end) {
    points.add(start ? *start : *end, 1.0, start ? 0 : 1);
    return points;
  }
  const bool start_deeper = start->overlap >= end->overlap;
  const ContactGeometry& deep = start_deeper ? *start : *end;
  const ContactGeometry& shallow = start_deeper ? *end : *start;
  const double w = std::clamp(shallow.overlap / deep.overlap, 0.0, 1.0);
  points.add(*start, start_deeper ? 1.0 - 0.5 * w : 0.5 * w, 0);
  points.add(*end, start_deeper ? 0.5 * w : 1.0 - 0.5 * w, 1);
  return points;
}

}  // namespace

ContactPoints plane_element_contacts(const Plane& plane, const SpheroCylinder& b) {
  return cap_contacts(plane_sphere_contact(plane, Sphere{b.start, b.radius}),
                      plane_sphere_contact(plane, Sphere{b.end, b.radius}));
}

ContactPoints cylinder_element_contacts(const Cylinder& wall, const SpheroCylinder& b) {
  return cap_contacts(cylinder_sphere_contact(wall, Sphere{b.start, b.radius}),
                      cylinder_sphere_contact(wall, Sphere{b.end, b.radius}));
}

ContactPoints element_element_contacts(const SpheroCylinder& a, const SpheroCylinder& b) {
  ContactPoints points;
  const std::optional<ContactGeometry> closest = element_element_contact(a, b);
  if (!closest) return points;
  // The overlap interval on A: where B's axis projects onto A's, clipped to A (an end of A
  // when the projection misses it). Its ends against B's axis.
  const Vec3 da = a.end - a.start;
  const double len2 = da.squaredNorm();
  double w = 0.0;
  std::optional<ContactGeometry> ends[2];
  if (len2 > 0.0) {
    const double u0 = std::clamp((b.start - a.start).dot(da) / len2, 0.0, 1.0);
    const double u1 = std::clamp((b.end - a.start).dot(da) / len2, 0.0, 1.0);
    const double u[2] = {std::min(u0, u1), std::max(u0, u1)};
    for (int k = 0; k < 2; ++k) {
      const Vec3 p = a.start + u[k] * da;
      const Vec3 q = b.start + closest_parameter_on_segment(p, b.start, b.end) * (b.end - b.start);
      ends[k] = convex_pair(p, a.radius, q, b.radius, closest->normal);
    }
    if (ends[0] && ends[1])
      w = std::clamp(std::min(ends[0]->overlap, ends[1]->overlap) / closest->overlap, 0.0, 1.0);
  }
  if (w < 1.0) points.add(*closest, 1.0 - w, 0);
  if (w > 0.0) {
    points.add(*ends[0], 0.5 * w, 1);
    points.add(*ends[1], 0.5 * w, 2);
  }
  return points;
}

std::optional<ContactGeometry> plane_sphere_contact(const Plane& plane, const Sphere& b) {
  const double h = signed_distance(plane, b.centre);
  const double overlap = b.radius - h;
  if (!(overlap > 0.0)) return std::nullopt;
  return wall_pair(plane.normal, overlap, b.centre - h * plane.normal, b.centre, b.radius,
                   b.radius);
}

std::optional<ContactGeometry> cylinder_sphere_contact(const Cylinder& wall, const Sphere& b) {
  return cylinder_point_contact(wall, b.centre, radial(wall, b.centre), b.radius,
                                any_perpendicular(wall.axis));
}

std::optional<ContactGeometry> sphere_element_contact(const Sphere& a, const SpheroCylinder& b) {
  const double s = closest_parameter_on_segment(a.centre, b.start, b.end);
  const Vec3 x_b = b.start + s * (b.end - b.start);
  return convex_pair(a.centre, a.radius, x_b, b.radius, any_perpendicular(b.end - b.start));
}

std::optional<ContactGeometry> sphere_sphere_contact(const Sphere& a, const Sphere& b) {
  return convex_pair(a.centre, a.radius, b.centre, b.radius, Vec3::UnitX());
}

}  // namespace fiberdem
