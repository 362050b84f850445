#include "hertz_mindlin.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tsuji_restitution.hpp"

namespace fiberdem {

namespace {

void check_material(const ContactMaterial& m) {
  if (!(m.youngs_modulus > 0.0)) throw std::invalid_argument("contact material: E must be > 0");
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5)) {
    throw std::invalid_argument("contact material: Poisson ratio must be in (-1, 0.5)");
  }
  if (!(m.restitution >= 1e-3 && m.restitution <= 1.0)) {
    throw std::invalid_argument("contact material: restitution must be in [1e-3, 1]");
  }
  if (!(m.friction >= 0.0)) throw std::invalid_argument("contact material: friction must be >= 0");
}

double shear_modulus(const ContactMaterial& m) {
  return m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
}

/// Clamped total normal force and the elastic part.
struct NormalPart {
  double elastic;
  double total;
};

NormalPart normal_part(const ContactPairProperties& p, double overlap, double v_n) {
  const double elastic = hertz_elastic_force(p, overlap);
  const double total = elastic - tsuji_damping_coefficient(p, overlap) * v_n;
  return {elastic, std::max(total, 0.0)};
}

}  // namespace

MaterialPair mix_materials(const ContactMaterial& a, const ContactMaterial& b) {
  check_material(a);
  check_material(b);
  const double inv_e = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                       (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus;
  const double inv_g =
      (2.0 - a.poisson_ratio) / shear_modulus(a) + (2.0 - b.poisson_ratio) / shear_modulus(b);
  if (!(inv_e > 0.0)) throw std::invalid_argument("mix_materials: both materials are rigid");
  MaterialPair m;
  m.E_star = 1.0 / inv_e;
  m.G_star = 1.0 / inv_g;
  m.restitution = std::min(a.restitution, b.restitution);
  m.friction = std::min(a.friction, b.friction);
  m.damping_alpha = tsuji_alpha_clamped(m.restitution);
  const double l = std::log(m.restitution);
  m.damping_beta = std::abs(l) / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
  return m;
}

double effective_mass(double m_a, double m_b) {
  if (std::isinf(m_a)) return m_b;
  if (std::isinf(m_b)) return m_a;
  return m_a * m_b / (m_a + m_b);
}

ContactPairProperties make_pair_properties(const MaterialPair& materials, double R_star,
                                           double m_star) {
  ContactPairProperties p;
  p.E_star = materials.E_star;
  p.G_star = materials.G_star;
  p.R_star = R_star;
  p.m_star = m_star;
  p.restitution = materials.restitution;
  p.friction = materials.friction;
  p.damping_alpha = materials.damping_alpha;
  p.damping_beta = materials.damping_beta;
  return p;
}

double hertz_stiffness(const ContactPairProperties& p) {
  return 4.0 / 3.0 * p.E_star * std::sqrt(p.R_star);
}

double hertz_elastic_force(const ContactPairProperties& p, double overlap) {
  if (!(overlap > 0.0)) return 0.0;
  return hertz_stiffness(p) * overlap * std::sqrt(overlap);
}

double hertz_elastic_energy(const ContactPairProperties& p, double overlap) {
  if (!(overlap > 0.0)) return 0.0;
  return 0.4 * hertz_stiffness(p) * overlap * overlap * std::sqrt(overlap);
}

double tsuji_damping_coefficient(const ContactPairProperties& p, double overlap) {
  if (!(overlap > 0.0)) return 0.0;
  return p.damping_alpha * std::sqrt(p.m_star * hertz_stiffness(p)) * std::sqrt(std::sqrt(overlap));
}

double mindlin_tangential_stiffness(const ContactPairProperties& p, double overlap) {
  if (!(overlap > 0.0)) return 0.0;
  return 8.0 * p.G_star * std::sqrt(p.R_star * overlap);
}

double mindlin_tangential_damping(const ContactPairProperties& p, double overlap) {
  return 2.0 * std::sqrt(5.0 / 6.0) * p.damping_beta *
         std::sqrt(mindlin_tangential_stiffness(p, overlap) * p.m_star);
}

Vec3 rotate_into_plane(const Vec3& xi, const Vec3& unit_normal) {
  const double len2 = xi.squaredNorm();
  if (len2 == 0.0) return xi;
  const Vec3 in_plane = xi - xi.dot(unit_normal) * unit_normal;
  const double in_len2 = in_plane.squaredNorm();
  if (in_len2 <= 1e-24 * len2) return Vec3::Zero();  // history along n: no direction to keep
  return in_plane * std::sqrt(len2 / in_len2);
}

ContactForceResult hertz_mindlin_force(const ContactPairProperties& p, const ContactGeometry& g,
                                       const Vec3& v_rel, const ContactHistory& history) {
  const Vec3& n = g.normal;
  const double d = g.overlap;
  const double v_n = v_rel.dot(n);
  const Vec3 v_t = v_rel - v_n * n;

  const NormalPart fn = normal_part(p, d, v_n);
  ContactForceResult r;
  r.normal_force = fn.total;
  r.dissipation_power = (fn.elastic - fn.total) * v_n;  // c v_n^2, or F_el v_n when clamped

  const Vec3 xi = rotate_into_plane(history.tangential_displacement, n);
  const double k_t = mindlin_tangential_stiffness(p, d);
  const double gamma_t = mindlin_tangential_damping(p, d);
  const Vec3 trial = -k_t * xi - gamma_t * v_t;
  const double cap = p.friction * fn.total;
  const double trial_len = trial.norm();
  r.tangential_force = trial_len > cap ? Vec3(trial * (cap / trial_len)) : trial;
  // Sliding: over the cap, or still loading a spring that the last commit left at the cap.
  r.sliding = trial_len > cap || (history.sliding && trial.dot(v_t) < 0.0);
  r.dissipation_power += r.sliding ? -r.tangential_force.dot(v_t) : gamma_t * v_t.squaredNorm();
  r.force_on_b = fn.total * n + r.tangential_force;
  r.elastic_energy = hertz_elastic_energy(p, d) + 0.5 * k_t * xi.squaredNorm();
  return r;
}

Vec3 turn_about_normal(const Vec3& xi, const Vec3& unit_normal, double angle) {
  if (angle == 0.0) return xi;
  return std::cos(angle) * xi + std::sin(angle) * unit_normal.cross(xi);
}

ContactHistory advance_history(const ContactPairProperties& p, const ContactGeometry& g,
                               const Vec3& v_rel, const ContactHistory& history, double dt,
                               double twist) {
  const Vec3& n = g.normal;
  const double d = g.overlap;
  const double v_n = v_rel.dot(n);
  const Vec3 v_t = v_rel - v_n * n;
  const double k_t = mindlin_tangential_stiffness(p, d);
  ContactHistory out;
  if (!(k_t > 0.0)) return out;
  Vec3 xi =
      turn_about_normal(rotate_into_plane(history.tangential_displacement, n), n, twist) + v_t * dt;
  const Vec3 trial = -k_t * xi - mindlin_tangential_damping(p, d) * v_t;
  const double cap = p.friction * normal_part(p, d, v_n).total;
  const double trial_len = trial.norm();
  if (trial_len > cap) {
    xi = -trial * (cap / trial_len) / k_t;  // the spring alone carries the capped force
    out.sliding = true;
  }
  out.tangential_displacement = xi;
  return out;
}

ContactForceResult hertz_mindlin_step(const ContactPairProperties& p, const ContactGeometry& g,
                                      const Vec3& v_rel, const ContactHistory& history_before,
                                      double dt, ContactHistory& history_after) {
  history_after = advance_history(p, g, v_rel, history_before, dt);
  return hertz_mindlin_force(p, g, v_rel, history_after);
}

double normal_contact_stiffness(const ContactPairProperties& p, double overlap) {
  if (!(overlap > 0.0)) return 0.0;
  return 1.5 * hertz_stiffness(p) * std::sqrt(overlap);
}

double contact_critical_step(const ContactPairProperties& p, double overlap) {
  return 2.0 * std::sqrt(p.m_star / normal_contact_stiffness(p, overlap));
}

double hertz_max_overlap(const ContactPairProperties& p, double speed) {
  return std::pow(15.0 * p.m_star * speed * speed / (16.0 * p.E_star * std::sqrt(p.R_star)), 0.4);
}

double hertz_contact_duration(const ContactPairProperties& p, double speed) {
  return 2.8682657 * std::pow(p.m_star * p.m_star / (p.R_star * p.E_star * p.E_star * speed), 0.2);
}

double hertz_speed_for_duration(const ContactPairProperties& p, double duration) {
  const double r = 2.8682657 / duration;
  return p.m_star * p.m_star / (p.R_star * p.E_star * p.E_star) * (r * r * r * r * r);
}

}  // namespace fiberdem
