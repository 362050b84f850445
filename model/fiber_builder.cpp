#include "fiber_builder.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace fiberdem {

BondStiffness beam_bond_stiffness(double radius, double bond_length, const FiberMaterial& m) {
  const double pi = std::numbers::pi;
  const double area = pi * radius * radius;
  const double second_moment = 0.25 * pi * std::pow(radius, 4);
  const double shear_modulus = m.bond_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return {m.bond_modulus * area / bond_length, shear_modulus * area / bond_length,
          m.bond_modulus * second_moment / bond_length,
          shear_modulus * 2.0 * second_moment / bond_length};
}

double bond_retardation_time(double radius, const FiberMaterial& m) {
  if (!(m.bond_damping > 0.0)) return 0.0;
  if (!(m.bond_modulus > 0.0) || !(m.density > 0.0))
    throw std::invalid_argument("bond damping needs a positive bond modulus and density");
  return 2.0 * m.bond_damping * (2.0 * radius) * std::sqrt(m.density / m.bond_modulus);
}

namespace {

/// Kelvin-Voigt bond damping: c = tau k in every mode.
BondDampingCoefficients bond_damping(const BondStiffness& k, double tau) {
  return {tau * k.normal, tau * k.shear, tau * k.bending, tau * k.twist};
}

}  // namespace

int add_fiber(DemSystem& sys, const FiberGeometry& g, const FiberMaterial& m) {
  const Vec3 axis = g.end - g.start;
  const double length = axis.norm();
  if (!(length > 0.0) || g.elements < 1 || !(g.radius > 0.0))
    throw std::invalid_argument("add_fiber: needs a positive length, radius and element count");
  const int n = g.elements;
  const double l = length / n, r = g.radius;
  const Vec3 t = axis / length;
  const Quat q0 = rotation_from_z(t);
  const double pi = std::numbers::pi;
  const double m_cyl = m.density * pi * r * r * l;
  const double m_cap = m.density * 2.0 / 3.0 * pi * r * r * r;
  const double cap_arm = 0.5 * l + 3.0 / 8.0 * r;  // cap centroid from the axis midpoint
  const double cap_transverse = 83.0 / 320.0 * m_cap * r * r, cap_axial = 0.4 * m_cap * r * r;
  const double cyl_transverse = m_cyl * (3.0 * r * r + l * l) / 12.0;
  const double cyl_axial = 0.5 * m_cyl * r * r;

  FiberRecord record;
  record.first_body = static_cast<int>(sys.body_count());
  record.elements = n;
  record.radius = r;
  record.element_length = l;
  record.end_offset = n > 1 ? m_cap * cap_arm / (m_cyl + m_cap) : 0.0;
  for (int i = 0; i < n; ++i) {
    BodyInertia in;
    const int caps = (i == 0) + (i == n - 1);
    in.mass = m_cyl + caps * m_cap;
    // e: distance of the centre of mass from the axis midpoint (toward the one cap); two caps
    // balance, so each sits cap_arm from the centre.
    const double e = caps == 1 ? record.end_offset : 0.0;
    const double it = cyl_transverse + m_cyl * e * e +
                      caps * (cap_transverse + m_cap * (cap_arm - e) * (cap_arm - e));
    in.moments = Vec3(it, it, cyl_axial + caps * cap_axial);
    const Vec3 midpoint = g.start + (i + 0.5) * l * t;
    const int body = sys.add_body(in, midpoint - q0 * record.axis_midpoint(i), q0);
    sys.initial_state().v[body] = g.velocity;
  }

  const double tau = bond_retardation_time(r, m);
  const BondStiffness k = beam_bond_stiffness(r, l, m);
  for (int i = 0; i + 1 < n; ++i) {
    const int a = record.first_body + i, b = a + 1;
    BondLink link{
        a,
        b,
        {},
        {},
        BeamBond({record.element_end(i), Quat::Identity()},
                 {record.element_start(i + 1), Quat::Identity()}, k, bond_damping(k, tau))};
    sys.add_bond(std::move(link));
  }
  if (g.clamp != FiberClamp::none) {
    const bool at_start = g.clamp == FiberClamp::start;
    const int body = at_start ? record.first_body : record.tip_body();
    const BondStiffness kc = beam_bond_stiffness(r, 0.5 * l, m);
    const BondDampingCoefficients cc = bond_damping(kc, tau);
    BondEndPose wall;
    wall.x = at_start ? g.start : g.end;
    wall.q = q0;
    const BondEndGeometry ghost{Vec3::Zero(), Quat::Identity()};
    const BondEndGeometry end{at_start ? record.start_anchor() : record.tip_anchor(),
                              Quat::Identity()};
    // Keep the fiber's order: the ghost precedes element 0 at the start and follows the last
    // element at the end (the bond law does not depend on the order; this keeps outputs tidy).
    BondLink link = at_start
                        ? BondLink{BondLink::fixed, body, wall, {}, BeamBond(ghost, end, kc, cc)}
                        : BondLink{body, BondLink::fixed, {}, wall, BeamBond(end, ghost, kc, cc)};
    sys.add_bond(std::move(link));
  }
  sys.add_fiber_record(record);
  return static_cast<int>(sys.fibers().size()) - 1;
}

}  // namespace fiberdem
