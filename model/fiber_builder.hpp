#pragma once
/// Builds a straight fiber of bonded sphero-cylinder elements into a DemSystem.
///
/// Geometry: the axis runs from `start` to `end` (centres of the two end caps), length L; it is
/// cut into n elements of cylinder length l = L/n whose body z axes point from start to end.
/// Element i spans the axis from start + i l t to start + (i + 1) l t; neighbours are bonded at
/// the shared cap centre (the common axis point).
///
/// Mass: rho pi r^2 per unit length (the caps overlapping at joints are not counted twice), plus
/// a half sphere m_cap = (2/3) pi r^3 rho on each end element, whose centroid lies 3r/8 beyond
/// the element's end. The body origin of every element is its true centre of mass: the axis
/// midpoint for interior elements; for an end element it is shifted toward its cap by
/// e = m_cap (l/2 + 3r/8) / (m_cyl + m_cap) (FiberRecord::end_offset; a single element carries
/// two caps and has e = 0). The principal moments are about that centre: the cylinder's
/// (1/12) m (3 r^2 + l^2) transverse and (1/2) m r^2 axial, plus m_cyl e^2 transversely, plus
/// each cap's own (83/320) m_cap r^2 transverse and (2/5) m_cap r^2 axial about its centroid and
/// m_cap (l/2 + 3r/8 - e)^2 transversely. The fiber as a whole then has exactly the mass, centre
/// of mass and inertia of a rigid sphero-cylinder rod. Bond anchors, FiberRecord::tip_anchor()
/// and start_anchor() are the axis points in these shifted body frames.
///
/// Bond damping (beta = FiberMaterial::bond_damping) is a Kelvin-Voigt material viscosity,
/// i.e. stiffness-proportional (Rayleigh) damping: every bond mode (normal, shear, bending,
/// twist; the clamp bond with its own l/2 stiffnesses too) gets c = tau k with the retardation
/// time tau = 2 beta d sqrt(rho / E_b), d = 2 r. Meaning of beta: Guo et al.'s per-bond ratio,
/// c = 2 beta sqrt(m k), evaluated for a fiber segment one diameter long (m = rho A d,
/// k = E_b A / d) and applied as the material viscosity eta = tau E_b of the whole fiber. The
/// damping matrix is then tau times the stiffness matrix, so every vibration mode j of the
/// fiber has the damping ratio zeta_j = tau omega_j / 2: the same for the same physical mode
/// whatever the element count (once the mode is resolved) and, at fixed geometry, whatever E_b
/// (omega_j scales as sqrt(E_b / rho)). The first bending mode of a cantilever has
/// zeta_1 = 3.52 beta (r/L)^2 and an axial wave of wavenumber k has zeta = beta k d: damping
/// grows with frequency, and beta is the ratio of the axial wave of wavelength 2 pi d. Unlike a
/// per-bond ratio, the damping of a wave does not depend on how finely the fiber is cut. (The
/// chain's highest modes get zeta = tau omega_max / 2, about 2 beta d / l for the axial one, so
/// short elements, l < d, shorten the explicit step; see DemSystem::critical_steps().)
///
/// Clamp model: a clamped end is bonded to a fixed ghost frame located at the clamped axis end
/// point with the element's rest orientation. The clamp bond joins that point to the end cap
/// centre of the first element, i.e. it carries the half element between the wall and the first
/// element's centre: its stiffnesses use bond length l/2. With this choice the hinge springs of
/// the chain sit at the nodes s_j = j l with stiffness E I / l (E I / (l/2) at the wall), and a
/// tip-loaded cantilever bends P L^3/(3 E I) (1 + 1/(2 n^2)): 0.5 % at n = 10, plus the shear
/// deflection P L/(G A) of the shear springs (a Timoshenko beam with shear factor 1). (A ghost
/// element of full length l would give 15 % at n = 10.)

#include "dem_system.hpp"

namespace fiberdem {

enum class FiberClamp { none, start, end };

struct FiberMaterial {
  double density = 0.0;        ///< kg/m^3
  double bond_modulus = 0.0;   ///< E_b, Pa
  double poisson_ratio = 0.3;  ///< G_b = E_b / (2 (1 + nu))
  double bond_damping =
      0.0;  ///< beta: material viscosity, see above (tau = 2 beta d sqrt(rho/E_b))
};

struct FiberGeometry {
  Vec3 start = Vec3::Zero();
  Vec3 end = Vec3::UnitZ();
  double radius = 0.0;  ///< m
  int elements = 1;
  FiberClamp clamp = FiberClamp::none;
  Vec3 velocity = Vec3::Zero();  ///< initial velocity of every element, m/s
};

/// Beam-theory stiffnesses of a bond of length l_b: k_n = E A/l_b, k_s = G A/l_b,
/// k_bend = E I/l_b, k_twist = G J/l_b with A = pi r^2, I = pi r^4/4, J = 2 I.
BondStiffness beam_bond_stiffness(double radius, double bond_length, const FiberMaterial& m);

/// Retardation time tau = 2 beta d sqrt(rho / E_b) of the bond damping (s); c = tau k per mode.
double bond_retardation_time(double radius, const FiberMaterial& m);

/// Appends the fiber's elements, bonds and clamp; returns the fiber's index in sys.fibers().
int add_fiber(DemSystem& sys, const FiberGeometry& g, const FiberMaterial& m);

}  // namespace fiberdem
