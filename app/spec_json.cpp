#include "app/spec_json.hpp"

namespace fiberdem {

nlohmann::json material_json(const MaterialSpec& m) {
  return {{"density", m.density},
          {"youngs_modulus", m.youngs_modulus},
          {"poisson_ratio", m.poisson_ratio},
          {"restitution", m.restitution},
          {"friction", m.friction},
          {"bond_modulus", m.bond_modulus.value_or(m.youngs_modulus)},
          {"bond_damping", m.bond_damping}};
}

nlohmann::json packing_json(const PackingSpec& p, double integrator_contact_fraction) {
  return {{"container_radius", p.container_radius},
          {"height", p.height},
          {"aspect_ratio", p.aspect_ratio},
          {"fiber_diameter", p.fiber_diameter},
          {"count", p.count},
          {"elements_per_fiber", p.elements_per_fiber},
          {"material", p.material},
          {"wall_material", p.wall_material.value_or(p.material)},
          {"plate_mass", p.plate_mass},
          {"max_overlap", p.max_overlap},
          {"settle_damping", p.settle_damping},
          {"max_time", p.max_time},
          {"check_interval", p.check_interval},
          {"rest_kinetic_fraction", p.rest_kinetic_fraction},
          {"rest_force_tolerance", p.rest_force_tolerance},
          {"contact_fraction", p.contact_fraction.value_or(integrator_contact_fraction)}};
}

}  // namespace fiberdem
