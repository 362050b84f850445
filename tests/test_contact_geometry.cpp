// Contact geometry: segment closest points against brute force, symmetry, and hand-computed
// wall, sphere and element cases.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "contact/closest_points.hpp"
#include "contact/contact_geometry.hpp"

namespace fiberdem {
namespace {

double point_segment_distance(const Vec3& x, const Vec3& a, const Vec3& b) {
  return (a + closest_parameter_on_segment(x, a, b) * (b - a) - x).norm();
}

/// Independent reference: the distance from P(s) to segment Q is convex in s (distance to a
/// convex set along an affine path), so a coarse scan plus golden-section search finds its
/// minimum to rounding.
double brute_force_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  auto f = [&](double s) { return point_segment_distance(p0 + s * (p1 - p0), q0, q1); };
  double best = std::numeric_limits<double>::infinity();
  const int n = 400;
  int i_best = 0;
  for (int i = 0; i <= n; ++i) {
    const double v = f(static_cast<double>(i) / n);
    if (v < best) {
      best = v;
      i_best = i;
    }
  }
  double lo = std::max(0.0, (i_best - 1.0) / n);
  double hi = std::min(1.0, (i_best + 1.0) / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 200; ++it) {
    const double m1 = hi - g * (hi - lo);
    const double m2 = lo + g * (hi - lo);
    if (f(m1) < f(m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return std::min(best, f(0.5 * (lo + hi)));
}

Vec3 random_vec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

void expect_consistent(const SegmentClosestPoints& cp, const Vec3& p0, const Vec3& p1,
                       const Vec3& q0, const Vec3& q1) {
  EXPECT_GE(cp.s, 0.0);
  EXPECT_LE(cp.s, 1.0);
  EXPECT_GE(cp.t, 0.0);
  EXPECT_LE(cp.t, 1.0);
  EXPECT_LT((cp.point_p - (p0 + cp.s * (p1 - p0))).norm(), 1e-14);
  EXPECT_LT((cp.point_q - (q0 + cp.t * (q1 - q0))).norm(), 1e-14);
  EXPECT_NEAR(cp.distance, (cp.point_q - cp.point_p).norm(), 1e-14);
}

TEST(ContactGeometry, SegmentClosestPointsMatchBruteForce) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int cases = 0;
  for (int kind = 0; kind < 7; ++kind) {
    for (int i = 0; i < 300; ++i) {
      const Vec3 p0 = random_vec(rng, 1.0);
      Vec3 p1 = p0 + random_vec(rng, 1.0);
      Vec3 q0 = random_vec(rng, 1.0);
      Vec3 q1 = q0 + random_vec(rng, 1.0);
      const Vec3 d = p1 - p0;
      switch (kind) {
        case 0:  // general
          break;
        case 1:  // exactly parallel (same or opposite direction, any offset)
          q1 = q0 + u(rng) * 1.5 * d;
          break;
        case 2:  // collinear: on the same line, overlapping or end to end
          q0 = p0 + (2.0 * u(rng)) * d;
          q1 = p0 + (2.0 * u(rng)) * d;
          break;
        case 3:  // nearly parallel (angle ~1e-12 .. 1e-5 rad)
        {
          const double size = std::pow(10.0, -12.0 + 7.0 * std::abs(u(rng)));  // sequenced
          q1 = q0 + d + size * random_vec(rng, 1.0);
        } break;
        case 4:  // crossing: Q passes through a point of P
          q0 = p0 + std::abs(u(rng)) * d - 0.5 * (q1 - q0);
          q1 = q0 + random_vec(rng, 1.0);
          q0 = p0 + std::abs(u(rng)) * d - 0.5 * (q1 - q0);
          break;
        case 5:  // P degenerate
          p1 = p0;
          break;
        case 6:  // both degenerate
          p1 = p0;
          q1 = q0;
          break;
      }
      const SegmentClosestPoints cp = closest_points_segments(p0, p1, q0, q1);
      expect_consistent(cp, p0, p1, q0, q1);
      EXPECT_NEAR(cp.distance, brute_force_distance(p0, p1, q0, q1), 1e-9) << "kind " << kind;
      // Swapping the segments gives the same distance and swaps the points.
      const SegmentClosestPoints sw = closest_points_segments(q0, q1, p0, p1);
      EXPECT_NEAR(sw.distance, cp.distance, 1e-12);
      if (kind != 3) {  // near-parallel minima are flat: points may differ within rounding
        EXPECT_LT((sw.point_p - cp.point_q).norm(), 1e-9) << "kind " << kind;
        EXPECT_LT((sw.point_q - cp.point_p).norm(), 1e-9) << "kind " << kind;
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 2100);
}

TEST(ContactGeometry, ParallelSegmentsUseOverlapMiddle) {
  // P = [0,2] on x, Q = [1,4] on x at y = 1: overlap [1,2], middle x = 1.5.
  const SegmentClosestPoints cp =
      closest_points_segments(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(4, 1, 0), Vec3(1, 1, 0));
  EXPECT_NEAR(cp.distance, 1.0, 1e-15);
  EXPECT_NEAR(cp.point_p.x(), 1.5, 1e-15);
  EXPECT_NEAR(cp.point_q.x(), 1.5, 1e-15);
  // Collinear, end to end with a gap of 0.5.
  const SegmentClosestPoints ee =
      closest_points_segments(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2.5, 0, 0), Vec3(1.5, 0, 0));
  EXPECT_NEAR(ee.distance, 0.5, 1e-15);
  EXPECT_EQ(ee.s, 1.0);
  EXPECT_EQ(ee.t, 1.0);
}

TEST(ContactGeometry, ElementElementCrossingAtRightAngle) {
  const double r = 1e-3;
  const SpheroCylinder a{Vec3(-0.01, 0, 0), Vec3(0.01, 0, 0), r};
  const SpheroCylinder b{Vec3(0.002, -0.01, 1.5e-3), Vec3(0.002, 0.01, 1.5e-3), r};
  const auto g = element_element_contact(a, b);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->overlap, 0.5e-3, 1e-15);
  EXPECT_LT((g->normal - Vec3::UnitZ()).norm(), 1e-14);
  EXPECT_LT((g->point_on_a - Vec3(0.002, 0, 0)).norm(), 1e-15);
  EXPECT_LT((g->point_on_b - Vec3(0.002, 0, 1.5e-3)).norm(), 1e-15);
  EXPECT_LT((g->point - Vec3(0.002, 0, 0.75e-3)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(g->curvature_radius, 0.5 * r);

  const auto sw = element_element_contact(b, a);
  ASSERT_TRUE(sw);
  EXPECT_DOUBLE_EQ(sw->overlap, g->overlap);
  EXPECT_LT((sw->normal + g->normal).norm(), 1e-14);
  EXPECT_LT((sw->point - g->point).norm(), 1e-15);

  const SpheroCylinder far{Vec3(0.002, -0.01, 2.1e-3), Vec3(0.002, 0.01, 2.1e-3), r};
  EXPECT_FALSE(element_element_contact(a, far));
}

TEST(ContactGeometry, ElementElementRandomSymmetry) {
  std::mt19937 rng(7);
  int contacts = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 a0 = random_vec(rng, 1.0), b0 = random_vec(rng, 1.0);
    const SpheroCylinder a{a0, a0 + random_vec(rng, 1.0), 0.3};
    const SpheroCylinder b{b0, b0 + random_vec(rng, 1.0), 0.2};
    const auto g = element_element_contact(a, b);
    const auto sw = element_element_contact(b, a);
    ASSERT_EQ(g.has_value(), sw.has_value());
    if (!g) continue;
    ++contacts;
    EXPECT_NEAR(g->normal.norm(), 1.0, 1e-14);
    EXPECT_NEAR(sw->overlap, g->overlap, 1e-13);
    EXPECT_LT((sw->normal + g->normal).norm(), 1e-9);
    EXPECT_LT((sw->point - g->point).norm(), 1e-9);
    EXPECT_NEAR(g->curvature_radius, 0.12, 1e-15);
    // The normal joins the two axis points, and the point sits in the middle of the overlap.
    EXPECT_NEAR((g->point_on_b - g->point_on_a).dot(g->normal), 0.5 - g->overlap, 1e-12);
    EXPECT_LT((g->point - (g->point_on_a + (0.3 - 0.5 * g->overlap) * g->normal)).norm(), 1e-12);
  }
  EXPECT_GT(contacts, 200);
}

TEST(ContactGeometry, IntersectingAxesGetPerpendicularNormal) {
  const SpheroCylinder a{Vec3(-1, 0, 0), Vec3(1, 0, 0), 0.1};
  const SpheroCylinder b{Vec3(0, -1, 0), Vec3(0, 1, 0), 0.1};
  const auto g = element_element_contact(a, b);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->overlap, 0.2, 1e-15);
  EXPECT_LT((g->normal - Vec3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((element_element_contact(b, a)->normal + Vec3::UnitZ()).norm(), 1e-15);
  // Coincident collinear axes: some unit normal perpendicular to them.
  const auto c = element_element_contact(a, SpheroCylinder{Vec3(-0.5, 0, 0), Vec3(2, 0, 0), 0.1});
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->normal.norm(), 1.0, 1e-15);
  EXPECT_NEAR(c->normal.x(), 0.0, 1e-15);
}

TEST(ContactGeometry, PlaneElement) {
  const Plane floor{Vec3(0, 0, 1), Vec3::UnitZ()};
  EXPECT_DOUBLE_EQ(signed_distance(floor, Vec3(5, 3, 1.25)), 0.25);
  EXPECT_DOUBLE_EQ(signed_distance(floor, Vec3(5, 3, 0.5)), -0.5);
  const double r = 0.1;
  // Tilted: start 0.06 above the floor, end 0.5 above -> start is the deepest point.
  const SpheroCylinder tilted{Vec3(0, 0, 1.06), Vec3(0.3, 0, 1.5), r};
  const ContactPoints gs = plane_element_contacts(floor, tilted);
  ASSERT_EQ(gs.count, 1);  // only the start cap touches: it carries the whole law
  EXPECT_EQ(gs.point[0].share, 1.0);
  EXPECT_EQ(gs.point[0].slot, 0);
  const ContactGeometry* g = &gs.point[0].geometry;
  EXPECT_NEAR(g->overlap, 0.04, 1e-14);
  EXPECT_EQ(g->normal, Vec3::UnitZ());
  EXPECT_EQ(g->point_on_b, tilted.start);
  EXPECT_LT((g->point_on_a - Vec3(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT((g->point - Vec3(0, 0, 0.98)).norm(), 1e-14);
  EXPECT_DOUBLE_EQ(g->curvature_radius, r);
  // Reversed element: the end is now the deepest point, same overlap.
  const ContactPoints rev =
      plane_element_contacts(floor, SpheroCylinder{tilted.end, tilted.start, r});
  ASSERT_EQ(rev.count, 1);
  EXPECT_EQ(rev.point[0].slot, 1);
  EXPECT_NEAR(rev.point[0].geometry.overlap, g->overlap, 1e-15);
  EXPECT_EQ(rev.point[0].geometry.point_on_b, tilted.start);
  // Lying flat: both caps, half each.
  const SpheroCylinder flat{Vec3(0, 0, 1.07), Vec3(0.4, 0.2, 1.07), r};
  const ContactPoints f = plane_element_contacts(floor, flat);
  ASSERT_EQ(f.count, 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_DOUBLE_EQ(f.point[k].share, 0.5);
    EXPECT_NEAR(f.point[k].geometry.overlap, 0.03, 1e-14);
  }
  EXPECT_EQ(f.point[0].geometry.point_on_b, flat.start);
  EXPECT_EQ(f.point[1].geometry.point_on_b, flat.end);
  // Both caps in, unequally: shares 1 - w/2 and w/2 with w = d_shallow / d_deep.
  const ContactPoints u =
      plane_element_contacts(floor, SpheroCylinder{Vec3(0, 0, 1.06), Vec3(0.4, 0, 1.08), r});
  ASSERT_EQ(u.count, 2);
  EXPECT_NEAR(u.point[0].share, 1.0 - 0.25, 1e-14);
  EXPECT_NEAR(u.point[1].share, 0.25, 1e-14);
  // Clear of the floor.
  EXPECT_EQ(plane_element_contacts(floor, SpheroCylinder{Vec3(0, 0, 1.1), Vec3(1, 0, 2), r}).count,
            0);
  // An oblique plane: normal (1,1,0)/sqrt2 through the origin, sphere-plane.
  const Plane wall{Vec3::Zero(), Vec3(1, 1, 0).normalized()};
  const auto s = plane_sphere_contact(wall, Sphere{Vec3(0.1, 0.1, 3), 0.2});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->overlap, 0.2 - 0.1 * std::sqrt(2.0), 1e-15);
  EXPECT_LT(s->point_on_a.head<2>().norm(), 1e-15);
  EXPECT_DOUBLE_EQ(s->curvature_radius, 0.2);
}

TEST(ContactGeometry, CylinderWallInside) {
  const Cylinder wall{Vec3(1, 1, 0), Vec3::UnitZ(), 0.5};
  const double r = 0.05;
  // End at radial distance 0.47 along +x: overlap 0.02; the other end near the axis.
  const SpheroCylinder e{Vec3(1.1, 1, 0.3), Vec3(1.47, 1, 0.4), r};
  const ContactPoints gs = cylinder_element_contacts(wall, e);
  ASSERT_EQ(gs.count, 1);
  EXPECT_EQ(gs.point[0].share, 1.0);
  const ContactGeometry* g = &gs.point[0].geometry;
  EXPECT_NEAR(g->overlap, 0.02, 1e-14);
  EXPECT_LT((g->normal + Vec3::UnitX()).norm(), 1e-15);  // from the wall inwards
  EXPECT_EQ(g->point_on_b, e.end);
  EXPECT_LT((g->point_on_a - Vec3(1.5, 1, 0.4)).norm(), 1e-15);
  EXPECT_LT((g->point - Vec3(1.51, 1, 0.4)).norm(), 1e-14);
  EXPECT_NEAR(g->curvature_radius, r * std::sqrt(0.5 / 0.45), 1e-15);
  // Parallel to the axis, radial direction (0.6, 0.8): both caps, half each.
  const Vec3 out(0.6, 0.8, 0.0);
  const SpheroCylinder par{Vec3(1, 1, 0) + 0.46 * out, Vec3(1, 1, 2) + 0.46 * out, r};
  const ContactPoints p = cylinder_element_contacts(wall, par);
  ASSERT_EQ(p.count, 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(p.point[k].share, 0.5, 1e-12);
    EXPECT_NEAR(p.point[k].geometry.overlap, 0.01, 1e-14);
    EXPECT_LT((p.point[k].geometry.normal + out).norm(), 1e-14);
  }
  EXPECT_NEAR(p.point[0].geometry.point_on_b.z(), 0.0, 1e-15);
  EXPECT_NEAR(p.point[1].geometry.point_on_b.z(), 2.0, 1e-15);
  // Inside and clear of the wall.
  EXPECT_EQ(
      cylinder_element_contacts(wall, SpheroCylinder{Vec3(1, 1, 0), Vec3(1.44, 1, 3), r}).count, 0);
  // Sphere in the cylinder.
  const auto s = cylinder_sphere_contact(wall, Sphere{Vec3(1, 0.6, 7), 0.2});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->overlap, 0.1, 1e-14);
  EXPECT_LT((s->normal - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_LT((s->point_on_a - Vec3(1, 0.5, 7)).norm(), 1e-15);
}

TEST(ContactGeometry, SpherePairs) {
  const auto ss = sphere_sphere_contact(Sphere{Vec3(0, 0, 0), 0.2}, Sphere{Vec3(0, 0.3, 0.4), 0.4});
  ASSERT_TRUE(ss);
  EXPECT_NEAR(ss->overlap, 0.1, 1e-15);
  EXPECT_LT((ss->normal - Vec3(0, 0.6, 0.8)).norm(), 1e-15);
  EXPECT_LT((ss->point - 0.15 * Vec3(0, 0.6, 0.8)).norm(), 1e-15);
  EXPECT_NEAR(ss->curvature_radius, 0.08 / 0.6, 1e-15);
  EXPECT_FALSE(sphere_sphere_contact(Sphere{Vec3(0, 0, 0), 0.2}, Sphere{Vec3(0, 0, 0.61), 0.4}));

  // Sphere beside the middle of an element, and past its end (cap contact).
  const SpheroCylinder e{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.05};
  const auto side = sphere_element_contact(Sphere{Vec3(0.4, 0, 0.2), 0.16}, e);
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->overlap, 0.01, 1e-15);
  EXPECT_LT((side->normal + Vec3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((side->point_on_b - Vec3(0.4, 0, 0)).norm(), 1e-15);
  EXPECT_NEAR(side->curvature_radius, 1.0 / (1.0 / 0.16 + 1.0 / 0.05), 1e-15);
  const auto cap = sphere_element_contact(Sphere{Vec3(1.2, 0, 0), 0.16}, e);
  ASSERT_TRUE(cap);
  EXPECT_NEAR(cap->overlap, 0.01, 1e-15);
  EXPECT_LT((cap->normal + Vec3::UnitX()).norm(), 1e-15);
  EXPECT_EQ(cap->point_on_b, e.end);
}

TEST(ContactGeometry, RigidMotionInvariance) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const Mat3 rot = Eigen::AngleAxisd(3.0 * std::abs(random_vec(rng, 1.0).x()),
                                       random_vec(rng, 1.0).normalized())
                         .toRotationMatrix();
    const Vec3 shift = random_vec(rng, 5.0);
    auto move = [&](const Vec3& x) -> Vec3 { return rot * x + shift; };
    const Vec3 a0 = random_vec(rng, 0.5), b0 = random_vec(rng, 0.5), c = random_vec(rng, 0.5);
    const SpheroCylinder a{a0, a0 + random_vec(rng, 1.0), 0.2};
    const SpheroCylinder b{b0, b0 + random_vec(rng, 1.0), 0.1};
    const Sphere s{c, 0.3};
    const auto ee = element_element_contact(a, b);
    const auto ee_moved = element_element_contact(SpheroCylinder{move(a.start), move(a.end), 0.2},
                                                  SpheroCylinder{move(b.start), move(b.end), 0.1});
    ASSERT_EQ(ee.has_value(), ee_moved.has_value());
    if (ee) {
      EXPECT_NEAR(ee_moved->overlap, ee->overlap, 1e-12);
      EXPECT_LT((ee_moved->normal - rot * ee->normal).norm(), 1e-9);
      EXPECT_LT((ee_moved->point - move(ee->point)).norm(), 1e-9);
      ++checked;
    }
    const auto se = sphere_element_contact(s, b);
    const auto se_moved = sphere_element_contact(Sphere{move(s.centre), 0.3},
                                                 SpheroCylinder{move(b.start), move(b.end), 0.1});
    ASSERT_EQ(se.has_value(), se_moved.has_value());
    if (se) {
      EXPECT_NEAR(se_moved->overlap, se->overlap, 1e-12);
      EXPECT_LT((se_moved->normal - rot * se->normal).norm(), 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(ContactGeometry, AnyPerpendicular) {
  for (const Vec3& v : {Vec3(1, 0, 0), Vec3(0, 0, -3), Vec3(1, 2, 3), Vec3(-1e-9, 1, 1e-9)}) {
    const Vec3 p = any_perpendicular(v);
    EXPECT_NEAR(p.norm(), 1.0, 1e-15);
    EXPECT_NEAR(p.dot(v), 0.0, 1e-15 * v.norm());
  }
}

/// Force (on B) and torque about `about` of a Hertz-like law share * overlap^1.5 along the
/// normal, summed over a pair's points: what a continuous contact must keep continuous.
std::pair<Vec3, Vec3> resultant(const ContactPoints& points, const Vec3& about) {
  Vec3 f = Vec3::Zero(), m = Vec3::Zero();
  for (int k = 0; k < points.count; ++k) {
    const ContactGeometry& g = points.point[k].geometry;
    const Vec3 fk = points.point[k].share * std::pow(g.overlap, 1.5) * g.normal;
    f += fk;
    m += (g.point - about).cross(fk);
  }
  return {f, m};
}

double share_sum(const ContactPoints& points) {
  double s = 0.0;
  for (int k = 0; k < points.count; ++k) s += points.point[k].share;
  return s;
}

TEST(ContactGeometry, ElementElementSideBySideTouchesAtBothEnds) {
  const double r = 0.5e-3, l = 2e-3, gap = 2 * r - 1e-6;
  const SpheroCylinder a{Vec3(0, 0, 0), Vec3(l, 0, 0), r};
  const SpheroCylinder b{Vec3(0, gap, 0), Vec3(l, gap, 0), r};
  const ContactPoints p = element_element_contacts(a, b);
  ASSERT_EQ(p.count, 2);
  EXPECT_DOUBLE_EQ(share_sum(p), 1.0);
  EXPECT_EQ(p.point[0].slot, 1);
  EXPECT_EQ(p.point[1].slot, 2);
  EXPECT_NEAR(p.point[0].geometry.point.x(), 0.0, 1e-15);
  EXPECT_NEAR(p.point[1].geometry.point.x(), l, 1e-15);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(p.point[k].share, 0.5, 1e-12);
    EXPECT_NEAR(p.point[k].geometry.overlap, 1e-6, 1e-15);
    EXPECT_LT((p.point[k].geometry.normal - Vec3::UnitY()).norm(), 1e-12);
  }
  // Staggered by half a length: the interval is the shared half.
  const ContactPoints h =
      element_element_contacts(a, SpheroCylinder{Vec3(0.5 * l, gap, 0), Vec3(1.5 * l, gap, 0), r});
  ASSERT_EQ(h.count, 2);
  EXPECT_NEAR(h.point[0].geometry.point.x(), 0.5 * l, 1e-15);
  EXPECT_NEAR(h.point[1].geometry.point.x(), l, 1e-15);
}

TEST(ContactGeometry, ElementElementCrossingAndPerpendicular) {
  const double r = 0.1;
  const SpheroCylinder a{Vec3(-1, 0, 0), Vec3(1, 0, 0), r};
  // 60 degrees: the interval ends are far out of reach, the closest points carry all.
  const Vec3 u(0.5, std::sqrt(0.75), 0.0);
  const SpheroCylinder b60{Vec3(0, 0, 0.19) - u, Vec3(0, 0, 0.19) + u, r};
  const ContactPoints c = element_element_contacts(a, b60);
  ASSERT_EQ(c.count, 1);
  EXPECT_EQ(c.point[0].slot, 0);
  EXPECT_EQ(c.point[0].share, 1.0);
  EXPECT_NEAR(c.point[0].geometry.overlap, 0.01, 1e-14);
  // Perpendicular: the interval shrinks to the closest point; the halves make the whole.
  const SpheroCylinder b90{Vec3(0.3, -1, 0.19), Vec3(0.3, 1, 0.19), r};
  const ContactPoints p = element_element_contacts(a, b90);
  const auto [f, m] = resultant(p, Vec3::Zero());
  EXPECT_DOUBLE_EQ(share_sum(p), 1.0);
  EXPECT_LT((f - std::pow(0.01, 1.5) * Vec3::UnitZ()).norm(), 1e-12 * f.norm());
  EXPECT_LT((m - Vec3(0.3, 0, 0.095).cross(f)).norm(), 1e-9 * m.norm());
}

// Turning a pair (or an element over a floor) through parallel must not make force or torque
// jump: before, the single contact point jumped from one end to the other.
TEST(ContactGeometry, ContactsAreContinuousThroughParallel) {
  const double r = 0.5e-3, l = 2e-3, overlap = 1e-6;
  auto pair_at = [&](double angle) {
    const Vec3 half = 0.5 * l * Vec3(std::cos(angle), std::sin(angle) * 0.6, std::sin(angle) * 0.8);
    const Vec3 centre(0.3 * l, 2 * r - overlap, 0.0);
    return element_element_contacts(SpheroCylinder{Vec3(0, 0, 0), Vec3(l, 0, 0), r},
                                    SpheroCylinder{centre - half, centre + half, r});
  };
  auto wall_at = [&](double angle) {
    const Vec3 half = 0.5 * l * Vec3(std::cos(angle), 0.0, std::sin(angle));
    const Vec3 centre(0.0, 0.0, r - overlap);
    return plane_element_contacts(Plane{Vec3::Zero(), Vec3::UnitZ()},
                                  SpheroCylinder{centre - half, centre + half, r});
  };
  for (const auto& contacts : {std::function<ContactPoints(double)>(pair_at),
                               std::function<ContactPoints(double)>(wall_at)}) {
    const auto [f0, m0] = resultant(contacts(0.0), Vec3(0.0, 0.0, 0.0));
    for (double angle : {1e-12, 1e-10, 1e-9, -1e-9}) {
      const auto [f, m] = resultant(contacts(angle), Vec3(0.0, 0.0, 0.0));
      // a tilt moves the ends by l angle: relative changes of order l angle / overlap
      const double expected = 10.0 * l * std::abs(angle) / overlap;
      EXPECT_LT((f - f0).norm(), expected * f0.norm()) << angle;
      EXPECT_LT((m - m0).norm(), expected * f0.norm() * l) << angle;
    }
  }
}

}  // namespace
}  // namespace fiberdem
