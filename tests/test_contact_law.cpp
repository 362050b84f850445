// Hertz-Mindlin contact law: mixing, conformance (force = -dE/d(delta)), tangential history,
// Coulomb cap, restitution calibration, and impacts integrated with velocity Verlet against the
// published Hertz numbers (Chung & Ooi 2011).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

#include "contact/contact_geometry.hpp"
#include "contact/hertz_mindlin.hpp"
#include "contact/tsuji_restitution.hpp"

namespace fiberdem {
namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
const ContactMaterial rigid_wall{inf, 0.3, 1.0, 1e6};

double sphere_mass(double density, double radius) {
  return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

// --- a small velocity Verlet driver for one contact between two rigid spheres / a wall ---------

struct Body {
  Vec3 x = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Vec3 w = Vec3::Zero();
  double m = inf;  ///< inf: fixed
  double inertia = inf;
};

struct ImpactRecord {
  Body a, b;               ///< after the contact
  double max_overlap = 0;  ///< m
  double max_force = 0;    ///< N, normal
  double duration = 0;     ///< s, from first overlap to overlap zero (interpolated)
  double dissipated = 0;   ///< J, integral of the dissipation power
  double kinetic_before = 0, kinetic_after = 0;
  int steps = 0;
};

double kinetic(const Body& b) {
  if (std::isinf(b.m)) return 0.0;
  return 0.5 * b.m * b.v.squaredNorm() + 0.5 * b.inertia * b.w.squaredNorm();
}

using GeometryFn = std::function<std::optional<ContactGeometry>(const Body&, const Body&)>;

/// Integrates from first touch (overlap 0 at t = 0) until the overlap returns to zero; `duration`
/// is then the time of the last overlapping step.
/// LAMMPS-style velocity Verlet: the force at x(n+1) sees the half-step velocity.
ImpactRecord simulate(const ContactPairProperties& p, Body a, Body b, const GeometryFn& geometry,
                      double dt) {
  ImpactRecord rec;
  rec.kinetic_before = kinetic(a) + kinetic(b);
  ContactHistory history;
  Vec3 force_b = Vec3::Zero(), torque_a = Vec3::Zero(), torque_b = Vec3::Zero();
  double t = 0.0;
  bool touched = false;
  auto kick = [&](Body& body, const Vec3& f, const Vec3& tq) {
    if (std::isinf(body.m)) return;
    body.v += 0.5 * dt * f / body.m;
    body.w += 0.5 * dt * tq / body.inertia;
  };
  for (int step = 0; step < 10'000'000; ++step) {
    kick(a, -force_b, torque_a);
    kick(b, force_b, torque_b);
    a.x += dt * a.v;
    b.x += dt * b.v;
    t += dt;
    ++rec.steps;
    const std::optional<ContactGeometry> g = geometry(a, b);
    if (!g) {
      force_b.setZero();
      torque_a.setZero();
      torque_b.setZero();
      if (touched) break;  // separated; no force in the second half kick either
      continue;
    }
    touched = true;
    const Vec3 v_rel = (b.v + b.w.cross(g->point - b.x)) - (a.v + a.w.cross(g->point - a.x));
    ContactHistory next;
    const ContactForceResult r = hertz_mindlin_step(p, *g, v_rel, history, dt, next);
    history = next;
    force_b = r.force_on_b;
    torque_a = (g->point - a.x).cross(-force_b);
    torque_b = (g->point - b.x).cross(force_b);
    rec.max_overlap = std::max(rec.max_overlap, g->overlap);
    rec.max_force = std::max(rec.max_force, r.normal_force);
    rec.dissipated += r.dissipation_power * dt;
    rec.duration = t;  // last time with overlap; completed below
    kick(a, -force_b, torque_a);
    kick(b, force_b, torque_b);
  }
  rec.a = a;
  rec.b = b;
  rec.kinetic_after = kinetic(a) + kinetic(b);
  return rec;
}

struct SphereOnPlane {
  double radius;
  std::optional<ContactGeometry> operator()(const Body&, const Body& b) const {
    return plane_sphere_contact(Plane{Vec3::Zero(), Vec3::UnitZ()}, Sphere{b.x, radius});
  }
};

/// Sphere dropped on the plane z = 0 from first touch with velocity v0 (and spin w0).
ImpactRecord sphere_on_wall(const ContactPairProperties& p, double radius, double mass,
                            const Vec3& v0, const Vec3& w0, double dt) {
  Body wall;
  Body ball;
  ball.x = Vec3(0, 0, radius);
  ball.v = v0;
  ball.w = w0;
  ball.m = mass;
  ball.inertia = 0.4 * mass * radius * radius;
  ImpactRecord rec = simulate(p, wall, ball, SphereOnPlane{radius}, dt);
  // Interpolate the end of the overlap: the ball separates at constant speed after the last step.
  const double z_end = rec.b.x.z();
  const double vz = rec.b.v.z();
  rec.duration = rec.duration + dt - (z_end - radius) / vz;
  return rec;
}

// --- mixing and pair properties ---------------------------------------------------------------

TEST(ContactLaw, MixingRule) {
  const ContactMaterial steel{210e9, 0.3, 0.8, 0.4};
  const ContactMaterial resin{3e9, 0.35, 0.4, 0.6};
  const MaterialPair m = mix_materials(steel, resin);
  const double e_star = 1.0 / ((1 - 0.09) / 210e9 + (1 - 0.35 * 0.35) / 3e9);
  const double g1 = 210e9 / 2.6, g2 = 3e9 / 2.7;
  const double g_star = 1.0 / (1.7 / g1 + 1.65 / g2);
  EXPECT_NEAR(m.E_star / e_star, 1.0, 1e-14);
  EXPECT_NEAR(m.G_star / g_star, 1.0, 1e-14);
  EXPECT_EQ(m.restitution, 0.4);
  EXPECT_EQ(m.friction, 0.4);
  EXPECT_NEAR(m.damping_alpha, tsuji_alpha_clamped(0.4), 1e-15);
  const double l = std::log(0.4);
  EXPECT_NEAR(m.damping_beta, -l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi), 1e-15);
  // Symmetric, and a rigid wall with e = 1 and large mu hands the body's own values through.
  const MaterialPair sym = mix_materials(resin, steel);
  EXPECT_EQ(sym.E_star, m.E_star);
  EXPECT_EQ(sym.G_star, m.G_star);
  const MaterialPair w = mix_materials(rigid_wall, resin);
  EXPECT_NEAR(w.E_star, 3e9 / (1 - 0.35 * 0.35), 1e-3);
  EXPECT_NEAR(w.G_star, g2 / 1.65, 1e-3);
  EXPECT_EQ(w.restitution, 0.4);
  EXPECT_EQ(w.friction, 0.6);
  EXPECT_EQ(effective_mass(inf, 2.0), 2.0);
  EXPECT_EQ(effective_mass(3.0, inf), 3.0);
  EXPECT_DOUBLE_EQ(effective_mass(2.0, 3.0), 1.2);
  EXPECT_THROW(mix_materials(rigid_wall, rigid_wall), std::invalid_argument);
  EXPECT_THROW(mix_materials(ContactMaterial{1e9, 0.3, 0.0, 0.5}, steel), std::invalid_argument);
}

// --- conformance ------------------------------------------------------------------------------

ContactPairProperties test_pair(double e, double mu) {
  const ContactMaterial mat{70e9, 0.25, e, mu};
  return make_pair_properties(mix_materials(mat, rigid_wall), 2e-3, 1e-3);
}

TEST(ContactLaw, NormalForceIsMinusEnergyGradient) {
  const ContactPairProperties p = test_pair(0.5, 0.3);
  for (double d : {1e-8, 1e-7, 1e-6, 1e-5}) {
    const double h = 1e-4 * d;
    const double fd = (hertz_elastic_energy(p, d + h) - hertz_elastic_energy(p, d - h)) / (2 * h);
    EXPECT_NEAR(fd / hertz_elastic_force(p, d), 1.0, 1e-7);
    const double kd = (hertz_elastic_force(p, d + h) - hertz_elastic_force(p, d - h)) / (2 * h);
    EXPECT_NEAR(kd / normal_contact_stiffness(p, d), 1.0, 1e-7);
  }
  // Through the geometry: moving the ball up by dz changes the energy by -F_z dz.
  const double radius = 2e-3, z = radius - 3e-6, h = 1e-10;
  auto energy = [&](double zz) {
    const auto g =
        plane_sphere_contact(Plane{Vec3::Zero(), Vec3::UnitZ()}, Sphere{Vec3(0, 0, zz), radius});
    return hertz_mindlin_force(p, *g, Vec3::Zero(), ContactHistory{}).elastic_energy;
  };
  const auto g =
      plane_sphere_contact(Plane{Vec3::Zero(), Vec3::UnitZ()}, Sphere{Vec3(0, 0, z), radius});
  const ContactForceResult r = hertz_mindlin_force(p, *g, Vec3::Zero(), ContactHistory{});
  EXPECT_NEAR(-(energy(z + h) - energy(z - h)) / (2 * h) / r.force_on_b.z(), 1.0, 1e-6);
  EXPECT_NEAR(r.force_on_b.head<2>().norm(), 0.0, 1e-20);
  EXPECT_EQ(r.dissipation_power, 0.0);
  EXPECT_FALSE(r.sliding);
}

TEST(ContactLaw, NoAttraction) {
  const ContactPairProperties p = test_pair(0.1, 0.3);
  ContactGeometry g;
  g.normal = Vec3::UnitZ();
  g.overlap = 1e-6;
  // Fast separation: the damping would pull; the total is clamped at zero.
  const ContactForceResult r = hertz_mindlin_force(p, g, Vec3(0, 0, 10.0), ContactHistory{});
  EXPECT_EQ(r.normal_force, 0.0);
  EXPECT_EQ(r.force_on_b, Vec3::Zero());
  EXPECT_NEAR(r.dissipation_power, hertz_elastic_force(p, g.overlap) * 10.0, 1e-12);
  // Approach: elastic plus damping.
  const ContactForceResult in = hertz_mindlin_force(p, g, Vec3(0, 0, -0.1), ContactHistory{});
  const double c = tsuji_damping_coefficient(p, g.overlap);
  EXPECT_NEAR(in.normal_force, hertz_elastic_force(p, g.overlap) + 0.1 * c, 1e-9);
  EXPECT_NEAR(in.dissipation_power, c * 0.01, 1e-12);
}

// --- tangential history ------------------------------------------------------------------------

TEST(ContactLaw, TangentialSpringRotatesIntoNewPlaneKeepingLength) {
  const ContactPairProperties p = test_pair(0.5, 0.5);
  const ContactHistory h{Vec3(2e-7, -1e-7, 0.0)};  // in the plane of n = z
  const double angle = 0.4;
  ContactGeometry g;
  g.normal = Vec3(std::sin(angle), 0.0, std::cos(angle));
  g.overlap = 2e-6;
  const Vec3 xi = rotate_into_plane(h.tangential_displacement, g.normal);
  EXPECT_NEAR(xi.norm(), h.tangential_displacement.norm(), 1e-22);
  EXPECT_NEAR(xi.dot(g.normal), 0.0, 1e-22);
  const ContactForceResult r = hertz_mindlin_force(p, g, Vec3::Zero(), h);
  ASSERT_FALSE(r.sliding);
  const double k_t = mindlin_tangential_stiffness(p, g.overlap);
  EXPECT_NEAR(r.tangential_force.norm(), k_t * xi.norm(), 1e-12 * k_t * xi.norm());
  EXPECT_NEAR(r.tangential_force.dot(g.normal), 0.0, 1e-15);
  EXPECT_NEAR(r.elastic_energy, hertz_elastic_energy(p, g.overlap) + 0.5 * k_t * xi.squaredNorm(),
              1e-24);
  // advance_history with no tangential motion rotates without stretching.
  const ContactHistory after = advance_history(p, g, Vec3::Zero(), h, 1e-6);
  EXPECT_NEAR(after.tangential_displacement.norm(), h.tangential_displacement.norm(), 1e-22);
  EXPECT_NEAR(after.tangential_displacement.dot(g.normal), 0.0, 1e-22);
  // The history adds v_t dt (the normal part of v_rel does not enter).
  const Vec3 v = Vec3(0.0, 1e-3, 0.0) - 1e-3 * g.normal;
  const ContactHistory moved = advance_history(p, g, v, ContactHistory{}, 1e-6);
  ASSERT_FALSE(moved.sliding);
  EXPECT_LT((moved.tangential_displacement - Vec3(0.0, 1e-9, 0.0)).norm(), 1e-24);
}

TEST(ContactLaw, CoulombCapStickThenSlip) {
  const double mu = 0.3;
  const ContactPairProperties p = test_pair(0.5, mu);
  ContactGeometry g;
  g.normal = Vec3::UnitZ();
  g.overlap = 1e-6;
  const double f_n = hertz_elastic_force(p, g.overlap);
  const double k_t = mindlin_tangential_stiffness(p, g.overlap);
  const double gamma_t = mindlin_tangential_damping(p, g.overlap);
  const Vec3 v(0.02, 0.0, 0.0);  // steady tangential sliding velocity of B on A
  const double slip_length = mu * f_n / k_t;
  const double dt = slip_length / v.x() / 200.0;
  ContactHistory h;
  bool slid = false;
  for (int i = 1; i <= 400; ++i) {
    ContactHistory next;
    const ContactForceResult r = hertz_mindlin_step(p, g, v, h, dt, next);
    h = next;
    EXPECT_LE(r.tangential_force.norm(), mu * r.normal_force * (1 + 1e-12));
    EXPECT_NEAR(r.normal_force, f_n, 1e-12 * f_n);
    if (!r.sliding) {
      ASSERT_FALSE(slid) << "stuck again at step " << i;
      EXPECT_NEAR(r.tangential_force.x(), -(k_t * v.x() * dt * i + gamma_t * v.x()), 1e-9 * f_n);
      EXPECT_NEAR(r.dissipation_power, gamma_t * v.squaredNorm(), 1e-12);
    } else {
      slid = true;
      EXPECT_NEAR(r.tangential_force.x(), -mu * f_n, 1e-12 * f_n);
      EXPECT_NEAR(r.dissipation_power, mu * f_n * v.x(), 1e-9 * mu * f_n * v.x());
      // The reset spring alone carries the capped force, stretched along the motion.
      EXPECT_TRUE(h.sliding);
      EXPECT_LT((-k_t * h.tangential_displacement - r.tangential_force).norm(), 1e-12 * f_n);
    }
  }
  EXPECT_TRUE(slid);
  // A stretched spring beyond the cap, evaluated purely, is capped and flagged.
  const ContactForceResult big =
      hertz_mindlin_force(p, g, Vec3::Zero(), ContactHistory{Vec3(0, 10 * slip_length, 0)});
  EXPECT_TRUE(big.sliding);
  EXPECT_NEAR(big.tangential_force.y(), -mu * f_n, 1e-12 * f_n);
}

// --- restitution --------------------------------------------------------------------------------

TEST(ContactLaw, CalibrationOfClampedDamping) {
  for (double e : {0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0}) {
    const double a = tsuji_alpha_clamped(e);
    EXPECT_NEAR(tsuji_restitution(a, true), e, 1e-9);
    // Antypov & Elliott's alpha is exact for the law with attraction ...
    EXPECT_NEAR(tsuji_restitution(tsuji_alpha_analytic(e), false), e, 1e-8);
    // ... and the clamp needs more damping for the same e.
    if (e < 1.0) {
      EXPECT_GT(a, tsuji_alpha_analytic(e));
    }
  }
  // Clamping with the analytic alpha raises e = 0.5 to 0.55.
  EXPECT_NEAR(tsuji_restitution(tsuji_alpha_analytic(0.5), true), 0.55, 0.001);
  EXPECT_THROW(tsuji_alpha_clamped(0.0), std::invalid_argument);
  EXPECT_THROW(tsuji_alpha_clamped(1.1), std::invalid_argument);
}

TEST(ContactLaw, AchievedRestitutionSphereWallIndependentOfSpeed) {
  const double m = 1e-3, radius = 5e-3;
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9, 1.0}) {
    const ContactMaterial ball{1e9, 0.3, e, 0.5};
    const ContactPairProperties p =
        make_pair_properties(mix_materials(rigid_wall, ball), radius, m);
    double lo = 1.0, hi = 0.0;
    for (double speed : {0.01, 0.1, 1.0}) {
      const double dt = hertz_contact_duration(p, speed) / 2000.0;
      const ImpactRecord rec = sphere_on_wall(p, radius, m, Vec3(0, 0, -speed), Vec3::Zero(), dt);
      const double achieved = rec.b.v.z() / speed;
      std::printf("  e_in %.2f  v %5.2f m/s  e_achieved %.5f\n", e, speed, achieved);
      EXPECT_NEAR(achieved, e, 0.01) << "speed " << speed;
      lo = std::min(lo, achieved);
      hi = std::max(hi, achieved);
    }
    EXPECT_LT(hi - lo, 1e-3) << "e " << e;  // speed independence
  }
}

TEST(ContactLaw, EnergyBudgetOfDampedImpact) {
  const double m = 1e-3, radius = 5e-3;
  for (double e : {0.2, 0.6}) {
    const ContactPairProperties p = make_pair_properties(
        mix_materials(rigid_wall, ContactMaterial{1e9, 0.3, e, 0.5}), radius, m);
    const double speed = 0.3;
    const ImpactRecord rec = sphere_on_wall(p, radius, m, Vec3(0, 0, -speed), Vec3::Zero(),
                                            hertz_contact_duration(p, speed) / 2000.0);
    EXPECT_NEAR((rec.kinetic_after + rec.dissipated) / rec.kinetic_before, 1.0, 2e-3);
    EXPECT_NEAR(rec.kinetic_after / rec.kinetic_before, e * e, 2e-3);
  }
}

// --- undamped Hertz impacts against the worked numbers (Chung & Ooi 2011) ------------------------

TEST(ContactLaw, HertzImpactGlassGlass) {
  const double radius = 0.010, rho = 2800, v = 20.0;
  const ContactMaterial glass{48e9, 0.20, 1.0, 0.0};
  const double m = sphere_mass(rho, radius);
  const ContactPairProperties p =
      make_pair_properties(mix_materials(glass, glass), 0.5 * radius, effective_mass(m, m));
  // Closed forms.
  EXPECT_NEAR(hertz_max_overlap(p, v) / 274.11e-6, 1.0, 1e-4);
  EXPECT_NEAR(hertz_elastic_force(p, hertz_max_overlap(p, v)) / 10696.9, 1.0, 1e-4);
  EXPECT_NEAR(hertz_contact_duration(p, v) / 40.339e-6, 1.0, 1e-4);
  // Two spheres, head on, integrated at t_c / 50.
  Body a, b;
  a.m = b.m = m;
  a.inertia = b.inertia = 0.4 * m * radius * radius;
  a.x = Vec3(-radius, 0, 0);
  b.x = Vec3(radius, 0, 0);
  a.v = Vec3(0.5 * v, 0, 0);
  b.v = Vec3(-0.5 * v, 0, 0);
  const double dt = hertz_contact_duration(p, v) / 50.0;
  const ImpactRecord rec = simulate(
      p, a, b,
      [radius](const Body& ba, const Body& bb) {
        return sphere_sphere_contact(Sphere{ba.x, radius}, Sphere{bb.x, radius});
      },
      dt);
  // Overlap returns to zero: distance crosses 2R between the last two steps.
  const double gap = (rec.b.x - rec.a.x).norm() - 2 * radius;
  const double duration = rec.duration + dt - gap / (rec.b.v - rec.a.v).norm();
  EXPECT_NEAR(rec.max_overlap / 274.11e-6, 1.0, 5e-3);
  EXPECT_NEAR(rec.max_force / 10696.9, 1.0, 5e-3);
  EXPECT_NEAR(duration / 40.339e-6, 1.0, 5e-3);
  EXPECT_NEAR((rec.b.v - rec.a.v).x() / v, 1.0, 1e-4);  // e = 1
  EXPECT_LT((rec.a.v + rec.b.v).norm(), 1e-12);         // momentum
  std::printf("  glass-glass: d_max %.3f um, F_max %.1f N, t_c %.3f us\n", rec.max_overlap * 1e6,
              rec.max_force, duration * 1e6);
}

TEST(ContactLaw, HertzImpactAluminiumOnRigidWall) {
  const double radius = 0.10, rho = 2699, v = 0.2;
  const ContactMaterial al{70e9, 0.30, 1.0, 0.0};
  const double m = sphere_mass(rho, radius);
  const ContactPairProperties p = make_pair_properties(mix_materials(rigid_wall, al), radius, m);
  EXPECT_NEAR(hertz_max_overlap(p, v) / 49.717e-6, 1.0, 1e-4);
  EXPECT_NEAR(hertz_elastic_force(p, hertz_max_overlap(p, v)) / 11369.9, 1.0, 1e-4);
  EXPECT_NEAR(hertz_contact_duration(p, v) / 731.66e-6, 1.0, 1e-4);
  const ImpactRecord rec = sphere_on_wall(p, radius, m, Vec3(0, 0, -v), Vec3::Zero(),
                                          hertz_contact_duration(p, v) / 50.0);
  EXPECT_NEAR(rec.max_overlap / 49.717e-6, 1.0, 5e-3);
  EXPECT_NEAR(rec.max_force / 11369.9, 1.0, 5e-3);
  EXPECT_NEAR(rec.duration / 731.66e-6, 1.0, 5e-3);
  EXPECT_NEAR(rec.b.v.z() / v, 1.0, 1e-4);
  std::printf("  Al-wall: d_max %.3f um, F_max %.1f N, t_c %.3f us\n", rec.max_overlap * 1e6,
              rec.max_force, rec.duration * 1e6);
}

TEST(ContactLaw, CriticalStep) {
  const ContactPairProperties p = test_pair(0.5, 0.3);
  const double d = 1e-6;
  const double k_eff = normal_contact_stiffness(p, d);
  EXPECT_NEAR(k_eff, 1.5 * hertz_stiffness(p) * std::sqrt(d), 1e-6 * k_eff);
  EXPECT_NEAR(contact_critical_step(p, d), 2.0 * std::sqrt(p.m_star / k_eff), 1e-18);
  // t_c = 2.9432752 d_max / v.
  EXPECT_NEAR(hertz_contact_duration(p, 0.5) / (2.9432752 * hertz_max_overlap(p, 0.5) / 0.5), 1.0,
              1e-7);
}

// --- oblique impact in gross sliding: rigid-body impulse theory (Chung & Ooi tests 4-8) ---------

TEST(ContactLaw, ObliqueImpactGrossSliding) {
  const double m = 1e-3, radius = 5e-3, mu = 0.1;
  for (double e : {0.5, 1.0}) {  // e = 1: no tangential dashpot, the spring rides the cap
    const ContactPairProperties p = make_pair_properties(
        mix_materials(rigid_wall, ContactMaterial{1e9, 0.3, e, mu}), radius, m);
    const double vn = 0.5, vt = 1.0;
    const ImpactRecord rec = sphere_on_wall(p, radius, m, Vec3(vt, 0, -vn), Vec3::Zero(),
                                            hertz_contact_duration(p, vn) / 2000.0);
    const double jn = m * (1.0 + e) * vn;  // normal impulse
    const double dv_ratio = (vt - rec.b.v.x()) / (mu * jn / m);
    const double dw_ratio = rec.b.w.y() / (radius * mu * jn / rec.b.inertia);
    const double budget = (rec.kinetic_after + rec.dissipated) / rec.kinetic_before;
    std::printf(
        "  oblique e %.1f: e_n %.5f, dv_t/(mu J_n/m) %.5f, dw/(R mu J_n/I) %.5f, "
        "(K1 + D)/K0 %.6f\n",
        e, rec.b.v.z() / vn, dv_ratio, dw_ratio, budget);
    EXPECT_NEAR(rec.b.v.z() / vn, e, 0.01);
    EXPECT_NEAR(dv_ratio, 1.0, 0.01);
    EXPECT_NEAR(dw_ratio, 1.0, 0.01);
    EXPECT_NEAR(rec.b.w.x(), 0.0, 1e-9);
    EXPECT_NEAR(budget, 1.0, 2e-3);  // energy budget including sliding friction
  }
}

}  // namespace
}  // namespace fiberdem
