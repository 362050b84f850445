#pragma once
/// Hertz-Mindlin contact law with Tsuji normal damping, a Mindlin tangential history spring and a
/// Coulomb cap. Pure functions: the caller (the integrator's contact list) owns the history.
///
/// Units SI. Sign conventions follow ContactGeometry: n points from A to B, v_rel is the velocity
/// of B's material point at the contact minus A's (world), v_n = v_rel . n (< 0: approaching),
/// v_t = v_rel - v_n n. The force on A is -force_on_b, both applied at geometry.point.
///
/// Normal:  F_n = max(0, k d^(3/2) - alpha sqrt(m* k) d^(1/4) v_n), k = (4/3) E* sqrt(R*).
///   The total is clamped at zero (no attraction). The clamp alone would raise the achieved
///   restitution (0.5 -> 0.55), so alpha is calibrated for the clamped law by
///   tsuji_alpha_clamped(e): the achieved e equals the input at every speed.
/// Tangential: xi is the history spring (m), kept in the contact plane;
///   F_t = -k_t xi - gamma_t v_t, k_t = 8 G* sqrt(R* d),
///   gamma_t = 2 sqrt(5/6) |beta| sqrt(k_t m*) (LIGGGHTS form, beta from the input e),
///   the total capped at |F_t| <= mu F_n. When capped, the history is reset to the spring length
///   that carries the capped force alone, xi = -F_t / k_t (Cundall-Strack, as LIGGGHTS). We do not
///   use LAMMPS granular's -(F_t + gamma_t v_t) / k_t: in fast sliding, where the dashpot alone
///   exceeds the cap, it leaves the spring stretched against the motion (pushing forwards), and
///   the oblique impact test lost 12 % of its friction impulse that way.
///
/// No rolling or twisting resistance: a contact transmits no moment beyond that of its force
/// about the bodies' centres, so a straight fiber on a plane rolls about its axis as freely as a
/// perfect cylinder. (Rolling-resistance models, e.g. the elastic-plastic spring-dashpot of Ai
/// et al. 2011 used for non-spherical DEM, are not implemented.)
///
/// Mixing rule for unlike materials: e = min(e_a, e_b), mu = min(mu_a, mu_b). A contact is as
/// lossy and as slippery as its worse partner, and a partner that should not matter (a rigid
/// wall) can be given e = 1 and a large mu, so that a restitution calibrated against a wall is
/// reproduced exactly (a geometric mean would turn e_wall = 1 into sqrt(e)).

#include "contact_geometry.hpp"
#include "model/so3.hpp"

namespace fiberdem {

/// Contact properties of one material; a wall gets one too.
struct ContactMaterial {
  double youngs_modulus = 0.0;  ///< Pa, > 0; +infinity: rigid
  double poisson_ratio = 0.3;   ///< in (-1, 0.5)
  double restitution = 0.5;     ///< normal coefficient of restitution, in [1e-3, 1]
  double friction = 0.5;        ///< Coulomb coefficient, >= 0
};

/// What two materials give a contact, independent of the bodies' sizes and masses. Building it
/// root-finds the damping (about 1 ms): do it once per pair of materials, not per contact.
struct MaterialPair {
  double E_star = 0.0;         ///< Pa: 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b
  double G_star = 0.0;         ///< Pa: 1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b, G = E/(2(1+nu))
  double restitution = 1.0;    ///< min(e_a, e_b)
  double friction = 0.0;       ///< min(mu_a, mu_b)
  double damping_alpha = 0.0;  ///< tsuji_alpha_clamped(restitution)
  double damping_beta = 0.0;   ///< |ln e| / sqrt(ln^2 e + pi^2), for the tangential damping
};

MaterialPair mix_materials(const ContactMaterial& a, const ContactMaterial& b);

/// Everything the law needs for one contact pair.
struct ContactPairProperties {
  double E_star = 0.0;         ///< Pa
  double G_star = 0.0;         ///< Pa
  double R_star = 0.0;         ///< m, normally ContactGeometry::curvature_radius
  double m_star = 0.0;         ///< kg, effective_mass(m_a, m_b)
  double restitution = 1.0;    ///< achieved normal restitution
  double friction = 0.0;       ///< mu
  double damping_alpha = 0.0;  ///< Tsuji coefficient (clamped-law calibrated)
  double damping_beta = 0.0;   ///< tangential damping factor
};

/// 1 / (1/m_a + 1/m_b), kg; an infinite (fixed) mass gives the other one.
double effective_mass(double m_a, double m_b);

ContactPairProperties make_pair_properties(const MaterialPair& materials, double R_star,
                                           double m_star);

/// Tangential displacement history of one contact, m, world frame (in the last committed
/// contact plane). Zero when the contact forms.
struct ContactHistory {
  Vec3 tangential_displacement = Vec3::Zero();
  bool sliding = false;  ///< the last update hit the Coulomb cap (the spring sits at the cap)
};

struct ContactForceResult {
  Vec3 force_on_b = Vec3::Zero();        ///< N, world; A gets -force_on_b
  double normal_force = 0.0;             ///< N, >= 0 (clamped total normal force)
  Vec3 tangential_force = Vec3::Zero();  ///< N, part of force_on_b in the contact plane
  /// J: (2/5) k d^(5/2) + 1/2 k_t |xi|^2, xi the history rotated into the current plane.
  double elastic_energy = 0.0;
  /// W: normal damping power, exactly (F_el - F_n) v_n >= 0, plus tangential damping
  /// gamma_t |v_t|^2 when sticking, or the sliding power -F_t . v_t >= 0 when sliding (the spring
  /// is then taken as frozen at the cap). Exact for sticking and steady sliding. While the cap
  /// grows (shrinks) the spring energy at the cap, 1/2 (mu F_n)^2 / k_t, is counted as dissipated
  /// (and then not): these cancel over a whole contact. Not captured: the change of k_t with d at
  /// fixed xi (the Mindlin spring with history is not conservative).
  double dissipation_power = 0.0;
  /// Over the cap, or the history was left at the cap and the motion keeps loading it.
  bool sliding = false;
};

// --- parts of the law -------------------------------------------------------------------------

/// k = (4/3) E* sqrt(R*), N/m^(3/2).
double hertz_stiffness(const ContactPairProperties& p);
/// Elastic normal force k d^(3/2), N; d <= 0 gives 0.
double hertz_elastic_force(const ContactPairProperties& p, double overlap);
/// Normal elastic energy (2/5) k d^(5/2), J.
double hertz_elastic_energy(const ContactPairProperties& p, double overlap);
/// Tsuji damping coefficient alpha sqrt(m* k) d^(1/4), N s/m.
double tsuji_damping_coefficient(const ContactPairProperties& p, double overlap);
/// Mindlin k_t = 8 G* sqrt(R* d), N/m.
double mindlin_tangential_stiffness(const ContactPairProperties& p, double overlap);
/// gamma_t = 2 sqrt(5/6) beta sqrt(k_t m*), N s/m.
double mindlin_tangential_damping(const ContactPairProperties& p, double overlap);
/// xi with its normal component removed and rescaled to its old length (zero if it was along n).
Vec3 rotate_into_plane(const Vec3& xi, const Vec3& unit_normal);
/// xi (in the plane normal to n) turned by `angle` (rad) about the unit normal n.
Vec3 turn_about_normal(const Vec3& xi, const Vec3& unit_normal, double angle);

// --- the law ----------------------------------------------------------------------------------

/// Force at a (trial) state, from the committed history; pure, no history change.
ContactForceResult hertz_mindlin_force(const ContactPairProperties& p, const ContactGeometry& g,
                                       const Vec3& v_rel, const ContactHistory& history);

/// History after an accepted step of length dt (s) ending at geometry g with velocity v_rel:
/// rotate into the current plane, turn it about the normal by `twist` (rad: the angle the
/// contact frame turned about n over the step, i.e. dt times the mean angular velocity of the
/// two bodies along n, so that the spring turns with a pair that rotates rigidly; Luding 2008),
/// add v_t dt, apply the Coulomb reset. Call once per accepted step, with the state the next
/// force evaluation starts from.
ContactHistory advance_history(const ContactPairProperties& p, const ContactGeometry& g,
                               const Vec3& v_rel, const ContactHistory& history, double dt,
                               double twist = 0.0);

/// Convenience for a plain explicit step (the LIGGGHTS/LAMMPS order): history_after =
/// advance_history(history_before), then the force with history_after.
ContactForceResult hertz_mindlin_step(const ContactPairProperties& p, const ContactGeometry& g,
                                      const Vec3& v_rel, const ContactHistory& history_before,
                                      double dt, ContactHistory& history_after);

// --- stiffness and time scales -----------------------------------------------------------------

/// Tangent normal stiffness dF/dd = 1.5 k d^(1/2), N/m.
double normal_contact_stiffness(const ContactPairProperties& p, double overlap);
/// Critical velocity Verlet step of the undamped normal mode at overlap d, 2 sqrt(m*/k_eff), s
/// (infinity for d <= 0).
/// m* should be the effective mass at the contact point (with lever arms, it can be well below the
/// translational one: a quarter of an element's mass at its end).
double contact_critical_step(const ContactPairProperties& p, double overlap);
/// Undamped Hertz impact at normal approach speed v > 0 (m/s): maximum overlap, m,
/// (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
double hertz_max_overlap(const ContactPairProperties& p, double speed);
/// Undamped Hertz contact duration, 2.8682657 (m*^2 / (R* E*^2 v))^(1/5), s.
double hertz_contact_duration(const ContactPairProperties& p, double speed);
/// The speed (m/s) at which hertz_contact_duration() is `duration` (s), without a pow: the
/// duration is longer at every lower speed (it falls as v^(-1/5)).
double hertz_speed_for_duration(const ContactPairProperties& p, double duration);

}  // namespace fiberdem
