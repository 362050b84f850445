#include "app/spec_json.hpp"

#include <filesystem>

namespace fiberdem {

using nlohmann::json;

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

namespace {

json vec3(const Vector3& a) {
  return json::array({a[0], a[1], a[2]});
}

}  // namespace

json case_json(const CaseSpec& c) {
  json j;
  j["source"] = c.source;
  j["run"] = {{"duration", c.run.duration},
              {"output_interval", c.run.output_interval},
              {"seed", c.run.seed},
              {"gravity", vec3(c.run.gravity)},
              {"global_damping", c.run.global_damping},
              {"energy_tolerance", c.run.energy_tolerance},
              {"checkpoint_interval", c.run.checkpoint_interval},
              {"max_overlap", c.run.max_overlap}};
  json integ = {{"method", c.integrator.method},
                {"linear_solver", c.integrator.linear_solver},
                {"petsc", {{"options", c.integrator.petsc_options}}},
                {"rtol", c.integrator.rtol},
                {"safety", c.integrator.safety},
                {"implicit_bonds", c.integrator.implicit_bonds},
                {"contact_fraction", c.integrator.contact_fraction}};
  // Every key, with null where the value is derived from the system at run time (summary.json
  // "integrator" has the resolved tolerances and the explicit step): the echo alone repeats
  // the run.
  const auto given = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  const AbsoluteTolerances& a = c.integrator.atol;
  integ["atol"] = {{"position", given(a.position)},
                   {"orientation", given(a.orientation)},
                   {"velocity", given(a.velocity)},
                   {"angular_velocity", given(a.angular_velocity)}};
  integ["dt"] = given(c.integrator.dt);
  integ["max_step"] = given(c.integrator.max_step);
  integ["order"] = given(c.integrator.order);
  j["integrator"] = integ;
  for (const auto& [name, m] : c.materials) j["materials"][name] = material_json(m);
  j["fibers"] = json::array();
  for (const FiberSpec& f : c.fibers)
    j["fibers"].push_back({{"material", f.material},
                           {"radius", f.radius},
                           {"start", vec3(f.start)},
                           {"end", vec3(f.end)},
                           {"elements", f.elements},
                           {"clamp", f.clamp == Clamp::start ? "start"
                                     : f.clamp == Clamp::end ? "end"
                                                             : "none"},
                           {"velocity", vec3(f.velocity)}});
  j["spheres"] = json::array();
  for (const SphereSpec& sp : c.spheres)
    j["spheres"].push_back({{"material", sp.material},
                            {"radius", sp.radius},
                            {"position", vec3(sp.position)},
                            {"velocity", vec3(sp.velocity)},
                            {"angular_velocity", vec3(sp.angular_velocity)},
                            {"fixed", sp.fixed}});
  j["planes"] = json::array();
  for (const PlaneSpec& pl : c.planes) {
    json plane = {{"name", pl.name},
                  {"point", vec3(pl.point)},
                  {"normal", vec3(pl.normal)},
                  {"material", pl.material}};
    if (pl.mass) plane["mass"] = *pl.mass;
    j["planes"].push_back(plane);
  }
  j["cylinders"] = json::array();
  for (const CylinderSpec& cy : c.cylinders)
    j["cylinders"].push_back({{"name", cy.name},
                              {"point", vec3(cy.point)},
                              {"axis", vec3(cy.axis)},
                              {"radius", cy.radius},
                              {"material", cy.material}});
  j["loads"] = json::array();
  for (const LoadSpec& l : c.loads)
    j["loads"].push_back({{"fiber", l.fiber},
                          {"at", l.at == LoadPoint::end ? "end" : "start"},
                          {"force", vec3(l.force)},
                          {"moment", vec3(l.moment)},
                          {"ramp", l.ramp}});
  if (c.packing) j["packing"] = packing_json(*c.packing, c.integrator.contact_fraction);
  // Absolute, so that the echo read back as a case (from another folder) finds the same file.
  if (c.bed)
    j["bed"] = {{"file", std::filesystem::absolute(c.bed->file).lexically_normal().string()}};
  if (c.impact)
    j["impact"] = {{"ball_diameter", c.impact->ball_diameter},
                   {"ball_speed", c.impact->ball_speed},
                   {"ball_gap", c.impact->ball_gap},
                   {"ball_material", c.impact->ball_material},
                   {"layers", c.impact->layers}};
  j["output"] = {{"dir", c.output.dir}, {"vtk", c.output.vtk}};
  return j;
}

}  // namespace fiberdem
