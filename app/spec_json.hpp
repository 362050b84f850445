#pragma once
/// JSON echoes of case tables, shared by summary.json's "inputs" (run_output.cpp) and the packing
/// file's "inputs" (packing.cpp), so that both spell a table the same way.

#include <nlohmann/json.hpp>

#include "app/case_spec.hpp"

namespace fiberdem {

/// density, youngs_modulus, poisson_ratio, restitution, friction, bond_modulus (resolved),
/// bond_damping.
nlohmann::json material_json(const MaterialSpec& m);

/// Every [packing] key, with wall_material and contact_fraction resolved (the latter against
/// the integrator's).
nlohmann::json packing_json(const PackingSpec& p, double integrator_contact_fraction);

/// The resolved case (summary.json's "inputs", a checkpoint's "inputs").
nlohmann::json case_json(const CaseSpec& c);

}  // namespace fiberdem
