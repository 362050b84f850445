// The fiber builder (model/fiber_builder.hpp) and the assembled DemSystem it fills: geometry,
// mass, bonds and clamp, the rest state, forces against the energy, and the critical steps.
#include "model/fiber_builder.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "integrators/velocity_verlet.hpp"
#include "model/dem_system.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kPi = std::numbers::pi;

FiberMaterial material(double modulus = 1e6, double damping = 0.0) {
  FiberMaterial m;
  m.density = 1200.0;
  m.bond_modulus = modulus;
  m.poisson_ratio = 0.3;
  m.bond_damping = damping;
  return m;
}

FiberGeometry geometry(int n, FiberClamp clamp, Vec3 start = Vec3(0.1, -0.2, 0.3),
                       Vec3 end = Vec3(0.4, 0.2, -0.1)) {
  FiberGeometry g;
  g.start = start;
  g.end = end;
  g.radius = 0.01;
  g.elements = n;
  g.clamp = clamp;
  return g;
}

/// Generalised coordinates of body i: x (3) and a world-frame rotation increment (3).
State displaced(const State& s, std::size_t body, int dof, double h) {
  State out = s;
  if (dof < 3) {
    out.x[body][dof] += h;
  } else {
    out.q[body] = test::rotate_world(out.q[body], h * Vec3::Unit(dof - 3));
  }
  return out;
}

TEST(FiberBuilder, BeamBondStiffness) {
  const FiberMaterial m = material(2e9);
  const double r = 0.003, l = 0.02;
  const BondStiffness k = beam_bond_stiffness(r, l, m);
  const double area = kPi * r * r, i = kPi * std::pow(r, 4) / 4, g = 2e9 / 2.6;
  EXPECT_NEAR(k.normal, 2e9 * area / l, 1e-12 * k.normal);
  EXPECT_NEAR(k.shear, g * area / l, 1e-12 * k.shear);
  EXPECT_NEAR(k.bending, 2e9 * i / l, 1e-12 * k.bending);
  EXPECT_NEAR(k.twist, g * 2 * i / l, 1e-12 * k.twist);
}

TEST(FiberBuilder, ElementsMassBondsAndGeometry) {
  for (const int n : {1, 2, 5, 12})
    for (const FiberClamp clamp : {FiberClamp::none, FiberClamp::start, FiberClamp::end}) {
      SCOPED_TRACE(testing::Message() << "n = " << n << " clamp " << static_cast<int>(clamp));
      DemSystem sys;
      const FiberGeometry g = geometry(n, clamp);
      const FiberMaterial m = material();
      EXPECT_EQ(add_fiber(sys, g, m), 0);
      const double length = (g.end - g.start).norm(), r = g.radius, l = length / n;
      const Vec3 t = (g.end - g.start) / length;

      ASSERT_EQ(sys.body_count(), static_cast<std::size_t>(n));
      ASSERT_EQ(sys.fibers().size(), 1u);
      EXPECT_EQ(sys.fibers()[0].elements, n);
      EXPECT_EQ(sys.fibers()[0].first_body, 0);
      EXPECT_NEAR(sys.fibers()[0].element_length, l, 1e-15);
      EXPECT_EQ(sys.bonds().size(), static_cast<std::size_t>(n - 1 + (clamp != FiberClamp::none)));

      double mass = 0.0;
      for (const BodyInertia& in : sys.inertia()) mass += in.mass;
      const double expected =
          m.density * kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r * m.density;
      EXPECT_NEAR(mass, expected, 1e-13 * expected);

      // Body origins: axis midpoints, except the end elements' centres of mass, shifted toward
      // the cap by e = m_cap (l/2 + 3r/8) / (m_cyl + m_cap) (none for a single element).
      const double m_cyl = m.density * kPi * r * r * l,
                   m_cap = m.density * 2.0 / 3.0 * kPi * r * r * r;
      const double e = n > 1 ? m_cap * (0.5 * l + 3.0 / 8.0 * r) / (m_cyl + m_cap) : 0.0;
      EXPECT_NEAR(sys.fibers()[0].end_offset, e, 1e-15);
      const State& s = sys.initial_state();
      for (int i = 0; i < n; ++i) {
        const double shift = n == 1 ? 0.0 : i == 0 ? -e : i == n - 1 ? e : 0.0;
        const Vec3 centre = g.start + ((i + 0.5) * l + shift) * t;
        EXPECT_LT((s.x[i] - centre).norm(), 1e-15);
        EXPECT_LT((s.x[i] - g.start).cross(t).norm(), 1e-15);  // on the axis
        EXPECT_LT((s.q[i] * Vec3::UnitZ() - t).norm(), 1e-15);
        EXPECT_EQ(s.v[i], Vec3::Zero());
        EXPECT_EQ(s.w[i], Vec3::Zero());
      }
      // Tip and start anchors are the axis end points.
      EXPECT_LT((sys.fiber_tip(s, 0) - g.end).norm(), 1e-15);
      const FiberRecord& f = sys.fibers()[0];
      EXPECT_LT((s.x[f.start_body()] + s.q[f.start_body()] * f.start_anchor() - g.start).norm(),
                1e-15);

      // Interior bonds use l, the clamp l/2; the clamp's fixed end sits at the clamped end point.
      const BondStiffness k_inner = beam_bond_stiffness(r, l, m);
      const BondStiffness k_clamp = beam_bond_stiffness(r, 0.5 * l, m);
      int clamps = 0;
      for (const BondLink& link : sys.bonds()) {
        const bool is_clamp = link.body_a == BondLink::fixed || link.body_b == BondLink::fixed;
        const BondStiffness& expect = is_clamp ? k_clamp : k_inner;
        EXPECT_DOUBLE_EQ(link.law.stiffness().normal, expect.normal);
        EXPECT_DOUBLE_EQ(link.law.stiffness().shear, expect.shear);
        EXPECT_DOUBLE_EQ(link.law.stiffness().bending, expect.bending);
        EXPECT_DOUBLE_EQ(link.law.stiffness().twist, expect.twist);
        if (is_clamp) {
          ++clamps;
          const bool at_start = link.body_a == BondLink::fixed;
          EXPECT_EQ(at_start, clamp == FiberClamp::start);
          const BondEndPose& wall = at_start ? link.fixed_a : link.fixed_b;
          EXPECT_LT((wall.x - (at_start ? g.start : g.end)).norm(), 1e-15);
          EXPECT_EQ(wall.v, Vec3::Zero());
          EXPECT_EQ(wall.w, Vec3::Zero());
          EXPECT_EQ(at_start ? link.body_b : link.body_a, at_start ? 0 : n - 1);
        } else {
          EXPECT_EQ(link.body_b, link.body_a + 1);
        }
      }
      EXPECT_EQ(clamps, clamp != FiberClamp::none ? 1 : 0);
      EXPECT_EQ(sys.implicit_coupling().size(), static_cast<std::size_t>(n - 1));
    }
}

TEST(FiberBuilder, TwoFibersTakeConsecutiveBodies) {
  DemSystem sys;
  add_fiber(sys, geometry(3, FiberClamp::start), material());
  EXPECT_EQ(add_fiber(sys, geometry(4, FiberClamp::none, Vec3(1, 0, 0), Vec3(1, 0, 1)), material()),
            1);
  EXPECT_EQ(sys.fibers()[1].first_body, 3);
  EXPECT_EQ(sys.fibers()[1].tip_body(), 6);
  const auto pairs = sys.implicit_coupling();
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {
      {0, 1}, {1, 2}, {3, 4}, {4, 5}, {5, 6}};
  EXPECT_EQ(pairs, expected);
}

TEST(FiberBuilder, RestFiberHasNoForces) {
  // Axes along -z exercise the fixed choice of rotation_from_z.
  const std::pair<Vec3, Vec3> axes[] = {{Vec3(0.1, -0.2, 0.3), Vec3(0.4, 0.2, -0.1)},
                                        {Vec3(0, 0, 1), Vec3(0, 0, 0)},
                                        {Vec3(0, 0, 0), Vec3(1e-7, 0, -1)},
                                        {Vec3(0, 0, 0), Vec3(0, 2, 0)}};
  for (const auto& [start, end] : axes)
    for (const FiberClamp clamp : {FiberClamp::none, FiberClamp::start, FiberClamp::end}) {
      DemSystem sys;
      const FiberMaterial m = material(1e9, 0.2);
      const FiberGeometry g = geometry(6, clamp, start, end);
      add_fiber(sys, g, m);
      Forces f;
      sys.implicit_forces(0.0, sys.initial_state(), f);
      const double l = (end - start).norm() / 6;
      const BondStiffness k = beam_bond_stiffness(g.radius, l, m);
      // Round-off of positions ~1e-16 m times the stiffness.
      for (std::size_t i = 0; i < sys.body_count(); ++i) {
        EXPECT_LT(f.force[i].norm(), 1e-14 * k.normal) << i;
        EXPECT_LT(f.torque[i].norm(), 1e-14 * k.normal * l) << i;
      }
      EXPECT_EQ(f.dissipation_power, 0.0);
      EXPECT_LT(sys.potential_energies(0.0, sys.initial_state()).bond, 1e-28 * k.normal);
    }
}

// DemSystem::implicit_forces against -d(potential_energies().bond)/d(x, phi) on a randomly
// perturbed clamped fiber (and a free one beside it), no gravity, no damping.
TEST(FiberBuilder, ForcesAreMinusEnergyGradient) {
  DemSystem sys;
  const FiberMaterial m = material(1e6);
  add_fiber(sys, geometry(5, FiberClamp::start), m);
  add_fiber(sys, geometry(3, FiberClamp::end, Vec3(1, 0, 0), Vec3(1, 0.3, 0.2)), m);
  add_fiber(sys, geometry(4, FiberClamp::none, Vec3(0, 1, 0), Vec3(0.3, 1, 0)), m);
  std::mt19937 rng(201);
  State s = sys.initial_state();
  const double l = sys.length_scale();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 0.05 * l);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 0.2));
  }
  Forces f;
  sys.implicit_forces(0.0, s, f);
  double scale = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    scale =
        std::max({scale, f.force[i].cwiseAbs().maxCoeff(), f.torque[i].cwiseAbs().maxCoeff() / l});
  ASSERT_GT(scale, 0.0);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int dof = 0; dof < 6; ++dof) {
      const double h = dof < 3 ? 1e-6 * l : 1e-6;
      const double up = sys.potential_energies(0.0, displaced(s, i, dof, h)).bond;
      const double down = sys.potential_energies(0.0, displaced(s, i, dof, -h)).bond;
      const double fd = -(up - down) / (2 * h);
      const double analytic = dof < 3 ? f.force[i][dof] : f.torque[i][dof - 3];
      const double unit = dof < 3 ? 1.0 : l;  // compare torques as force times l
      EXPECT_NEAR(analytic / unit, fd / unit, 1e-6 * scale) << "body " << i << " dof " << dof;
    }
}

TEST(FiberBuilder, CriticalStepsScaleAsInverseSquareRootOfModulus) {
  for (const double beta : {0.0, 0.3}) {
    auto steps = [&](double modulus) {
      DemSystem sys;
      add_fiber(sys, geometry(8, FiberClamp::start), material(modulus, beta));
      return sys.critical_steps();
    };
    const CriticalSteps soft = steps(1e4), stiff = steps(1e10);
    for (const auto& [a, b] : {std::pair{soft.bond_axial, stiff.bond_axial},
                               {soft.bond_shear, stiff.bond_shear},
                               {soft.bond_bending, stiff.bond_bending},
                               {soft.bond_twist, stiff.bond_twist}}) {
      EXPECT_GT(b, 0.0);
      EXPECT_TRUE(std::isfinite(a));
      EXPECT_NEAR(a / b, 1e3, 1e-9 * 1e3) << "beta " << beta;
    }
    EXPECT_EQ(soft.contact, CriticalSteps::none);
    EXPECT_GT(soft.bond, 0.0);
    EXPECT_DOUBLE_EQ(soft.min(), std::min({soft.bond_axial, soft.bond_shear, soft.bond_bending,
                                           soft.bond_twist, soft.bond}));
    if (beta > 0.0) {
      // Damping shortens the limit by sqrt(1 + zeta^2) - zeta.
      DemSystem undamped;
      add_fiber(undamped, geometry(8, FiberClamp::start), material(1e4, 0.0));
      EXPECT_LT(soft.bond_axial, undamped.critical_steps().bond_axial);
    }
  }
  DemSystem single;  // one element, no bond: no stiff mode
  add_fiber(single, geometry(1, FiberClamp::none), material());
  EXPECT_EQ(single.critical_steps().min(), CriticalSteps::none);
}

// The fiber as a whole is a rigid sphero-cylinder rod (a cylinder of length L and two half
// spheres): total mass, centre of mass and inertia tensor about it, summed over the elements
// with the parallel axis theorem, match the analytic values.
TEST(FiberBuilder, MassCentreAndInertiaOfASpheroCylinderRod) {
  for (const int n : {1, 2, 3, 12}) {
    SCOPED_TRACE(testing::Message() << "n = " << n);
    DemSystem sys;
    const FiberGeometry g = geometry(n, FiberClamp::none);
    const FiberMaterial m = material();
    add_fiber(sys, g, m);
    const double length = (g.end - g.start).norm(), r = g.radius, rho = m.density;
    const Vec3 t = (g.end - g.start) / length;
    const double m_cyl = rho * kPi * r * r * length, m_cap = rho * 2.0 / 3.0 * kPi * r * r * r;
    const double mass = m_cyl + 2.0 * m_cap;
    const double arm = 0.5 * length + 3.0 / 8.0 * r;  // cap centroid from the rod's centre
    const double transverse = m_cyl * (3.0 * r * r + length * length) / 12.0 +
                              2.0 * m_cap * (83.0 / 320.0 * r * r + arm * arm);
    const double axial = 0.5 * m_cyl * r * r + 2.0 * 0.4 * m_cap * r * r;
    const Mat3 expected = transverse * Mat3::Identity() + (axial - transverse) * t * t.transpose();

    const State& s = sys.initial_state();
    double total = 0.0;
    Vec3 moment = Vec3::Zero();
    for (std::size_t i = 0; i < sys.body_count(); ++i) {
      total += sys.inertia()[i].mass;
      moment += sys.inertia()[i].mass * s.x[i];
    }
    const Vec3 centre = moment / total;
    EXPECT_NEAR(total, mass, 1e-13 * mass);
    EXPECT_LT((centre - 0.5 * (g.start + g.end)).norm(), 1e-14 * length);
    Mat3 inertia = Mat3::Zero();
    for (std::size_t i = 0; i < sys.body_count(); ++i) {
      const Vec3 d = s.x[i] - centre;
      inertia += world_inertia(s.q[i], sys.inertia()[i].moments) +
                 sys.inertia()[i].mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    }
    EXPECT_LT((inertia - expected).norm(), 1e-12 * expected.norm()) << inertia << "\n" << expected;
  }
}

// Gravity on a free fiber at any tilt: every element falls with g, nothing turns, the bonds stay
// unloaded (the body origins are the centres of mass, so gravity exerts no torque about them).
TEST(FiberBuilder, GravityOnAFreeFiberCausesNoRotation) {
  DemSystem sys;
  const FiberGeometry g = geometry(5, FiberClamp::none);
  add_fiber(sys, g, material(1e7, 0.1));
  const Vec3 gravity(0.0, 0.0, -9.81);
  sys.set_gravity(gravity);
  IntegratorSettings settings;
  settings.method = "explicit";
  VelocityVerletIntegrator verlet(sys, sys.initial_state(), 0.0, settings);
  const double t_end = 2000.0 * verlet.step_size();
  verlet.advance_to(t_end);
  const State& s = verlet.state();
  const State& s0 = sys.initial_state();
  const double length = (g.end - g.start).norm();
  for (std::size_t i = 0; i < s.size(); ++i) {
    // round-off only (the inertia is inverted through the body frame, R (R^T L / I))
    EXPECT_LT(s.w[i].norm() * length, 1e-11 * gravity.norm() * t_end) << i;
    EXPECT_LT(test::angle_between(s.q[i], s0.q[i]), 1e-12) << i;
    EXPECT_LT((s.v[i] - gravity * t_end).norm(), 1e-12 * gravity.norm() * t_end) << i;
  }
  EXPECT_LT(sys.potential_energies(t_end, s).bond, 1e-20 * kinetic_energy(s, sys.inertia()));
}

// The critical step is a stability bound: it must not exceed 2 / omega_max of the linearised
// fiber (from the stiffness matrix by finite differences of the forces, and the mass matrix),
// and should not be needlessly small.
TEST(FiberBuilder, CriticalStepBoundsHighestFrequency) {
  for (const FiberClamp clamp : {FiberClamp::none, FiberClamp::start}) {
    DemSystem sys;
    add_fiber(sys, geometry(6, clamp), material(1e7));
    const State& s = sys.initial_state();
    const std::size_t n = 6 * sys.body_count();
    Eigen::MatrixXd k(n, n), mass = Eigen::MatrixXd::Zero(n, n);
    const double l = sys.length_scale();
    for (std::size_t j = 0; j < sys.body_count(); ++j)
      for (int dof = 0; dof < 6; ++dof) {
        const double h = dof < 3 ? 1e-7 * l : 1e-7;
        Forces up, down;
        sys.implicit_forces(0.0, displaced(s, j, dof, h), up);
        sys.implicit_forces(0.0, displaced(s, j, dof, -h), down);
        for (std::size_t i = 0; i < sys.body_count(); ++i) {
          k.block<3, 1>(6 * i, 6 * j + dof) = -(up.force[i] - down.force[i]) / (2 * h);
          k.block<3, 1>(6 * i + 3, 6 * j + dof) = -(up.torque[i] - down.torque[i]) / (2 * h);
        }
      }
    for (std::size_t i = 0; i < sys.body_count(); ++i) {
      mass.block<3, 3>(6 * i, 6 * i) = sys.inertia()[i].mass * Mat3::Identity();
      mass.block<3, 3>(6 * i + 3, 6 * i + 3) = world_inertia(s.q[i], sys.inertia()[i].moments);
    }
    const Eigen::MatrixXd ks = 0.5 * (k + k.transpose());
    EXPECT_LT((k - ks).norm(), 1e-5 * k.norm());  // conservative: symmetric at rest
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(ks, mass);
    ASSERT_EQ(eig.info(), Eigen::Success);
    const double omega_max = std::sqrt(eig.eigenvalues().maxCoeff());
    const double dt = sys.critical_steps().min();
    std::printf("clamp %d: critical step %.4e s, 2/omega_max %.4e s, ratio %.3f\n",
                static_cast<int>(clamp), dt, 2.0 / omega_max, dt * omega_max / 2.0);
    EXPECT_LE(dt, 2.0 / omega_max) << "clamp " << static_cast<int>(clamp);
    EXPECT_GT(dt, 0.25 * 2.0 / omega_max) << "clamp " << static_cast<int>(clamp);
  }
}

}  // namespace
}  // namespace fiberdem
