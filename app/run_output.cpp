#include "run_output.hpp"

#include <fmt/format.h>
#include <fmt/os.h>
#include <fstream>
#include <nlohmann/json.hpp>

#ifndef FIBERDEM_VERSION
#define FIBERDEM_VERSION "unknown"
#endif

namespace fiberdem {

using nlohmann::json;

namespace {

json vec(const Vector3& a) {
  return json::array({a[0], a[1], a[2]});
}
json vec(const Vec3& a) {
  return json::array({a.x(), a.y(), a.z()});
}
json finite_or_null(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

json case_json(const CaseSpec& c) {
  json j;
  j["source"] = c.source;
  j["run"] = {{"duration", c.run.duration},
              {"output_interval", c.run.output_interval},
              {"seed", c.run.seed},
              {"gravity", vec(c.run.gravity)},
              {"global_damping", c.run.global_damping},
              {"energy_tolerance", c.run.energy_tolerance}};
  json integ = {{"method", c.integrator.method},
                {"linear_solver", c.integrator.linear_solver},
                {"rtol", c.integrator.rtol},
                {"safety", c.integrator.safety}};
  if (c.integrator.dt) integ["dt"] = *c.integrator.dt;
  if (c.integrator.max_step) integ["max_step"] = *c.integrator.max_step;
  if (c.integrator.order) integ["order"] = *c.integrator.order;
  j["integrator"] = integ;
  for (const auto& [name, m] : c.materials)
    j["materials"][name] = {{"density", m.density},
                            {"youngs_modulus", m.youngs_modulus},
                            {"poisson_ratio", m.poisson_ratio},
                            {"restitution", m.restitution},
                            {"friction", m.friction},
                            {"bond_modulus", m.bond_modulus.value_or(m.youngs_modulus)},
                            {"bond_damping", m.bond_damping}};
  j["fibers"] = json::array();
  for (const FiberSpec& f : c.fibers)
    j["fibers"].push_back({{"material", f.material},
                           {"radius", f.radius},
                           {"start", vec(f.start)},
                           {"end", vec(f.end)},
                           {"elements", f.elements},
                           {"clamp", f.clamp == Clamp::start ? "start"
                                     : f.clamp == Clamp::end ? "end"
                                                             : "none"},
                           {"velocity", vec(f.velocity)}});
  j["loads"] = json::array();
  for (const LoadSpec& l : c.loads)
    j["loads"].push_back({{"fiber", l.fiber},
                          {"at", l.at == LoadPoint::end ? "end" : "start"},
                          {"force", vec(l.force)},
                          {"moment", vec(l.moment)},
                          {"ramp", l.ramp}});
  if (c.packing) {
    const PackingSpec& p = *c.packing;
    j["packing"] = {{"container_radius", p.container_radius},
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
                    {"rest_force_tolerance", p.rest_force_tolerance}};
  }
  if (c.bed) j["bed"] = {{"file", c.bed->file}};
  if (c.impact)
    j["impact"] = {{"ball_diameter", c.impact->ball_diameter},
                   {"ball_speed", c.impact->ball_speed},
                   {"ball_gap", c.impact->ball_gap},
                   {"ball_material", c.impact->ball_material},
                   {"layers", c.impact->layers}};
  j["output"] = {{"dir", c.output.dir}, {"vtk", c.output.vtk}};
  return j;
}

void write_json(const std::filesystem::path& file, const json& j) {
  std::ofstream out(file);
  out << j.dump(2) << '\n';
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

}  // namespace

nlohmann::json solver_statistics_json(const SolverStats& s) {
  return {{"steps", s.steps},
          {"failed_steps", s.failed_steps},
          {"rhs_evaluations", s.rhs_evaluations},
          {"jacobian_evaluations", s.jacobian_evaluations},
          {"newton_iterations", s.newton_iterations},
          {"newton_failures", s.newton_failures},
          {"linear_setups", s.linear_setups},
          {"linear_iterations", s.linear_iterations},
          {"stability_limited_steps", s.stability_limited_steps},
          {"quaternion_renormalisations", s.quaternion_renormalisations},
          {"last_step", s.last_step},
          {"min_step", s.min_step},
          {"max_step", s.max_step},
          {"last_order", s.current_order}};
}

void write_timeseries_csv(const std::filesystem::path& file, const SimulationResult& r) {
  auto out = fmt::output_file(file.string());
  for (std::size_t i = 0; i < r.columns.size(); ++i) out.print("{}{}", i ? "," : "", r.columns[i]);
  out.print("\n");
  for (const auto& row : r.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out.print("{}{:.12g}", i ? "," : "", row[i]);
    out.print("\n");
  }
}

void write_summary_json(const std::filesystem::path& file, const CaseSpec& spec,
                        const DemSystem& system, const SimulationResult& r, const json& extra) {
  json j;
  j["code"] = {{"name", "fiberdem"}, {"version", FIBERDEM_VERSION}};
  j["status"] = r.failed ? "failed" : "completed";
  if (r.failed) j["error"] = r.error;
  j["inputs"] = case_json(spec);
  j["model"] = {{"bodies", system.body_count()},
                {"bonds", system.bonds().size()},
                {"fibers", system.fibers().size()}};
  const Tolerances& t = r.tolerances;
  j["integrator"] = {{"method", r.method},
                     {"rtol", spec.integrator.rtol},
                     {"atol",
                      {{"position", t.position},
                       {"orientation", t.orientation},
                       {"velocity", t.velocity},
                       {"angular_velocity", t.angular_velocity}}}};
  if (r.explicit_step > 0.0) j["integrator"]["explicit_step"] = r.explicit_step;
  const CriticalSteps& c = r.critical_steps;
  j["critical_steps"] = {{"bond_axial", finite_or_null(c.bond_axial)},
                         {"bond_shear", finite_or_null(c.bond_shear)},
                         {"bond_bending", finite_or_null(c.bond_bending)},
                         {"bond_twist", finite_or_null(c.bond_twist)},
                         {"bond", finite_or_null(c.bond)},
                         {"contact", finite_or_null(c.contact)},
                         {"min", finite_or_null(c.min())}};
  j["solver_statistics"] = solver_statistics_json(r.stats);
  j["wall_time_s"] = r.wall_time;
  j["final_time_s"] = r.final_time;
  j["max_quaternion_norm_drift"] = r.max_quaternion_drift;
  j["energy_scale_J"] = r.energy_scale;
  j["max_energy_balance_over_scale"] = finite_or_null(r.max_energy_imbalance);
  if (r.failed) j["checkpoint_time_s"] = r.checkpoint_time;
  if (!r.rows.empty()) {
    json final;
    for (std::size_t i = 0; i < r.columns.size(); ++i) final[r.columns[i]] = r.rows.back()[i];
    j["final"] = final;
  }
  for (const auto& [key, value] : extra.items()) j[key] = value;
  write_json(file, j);
}

void write_checkpoint_json(const std::filesystem::path& file, const SimulationResult& r) {
  json bodies = json::array();
  const State& s = r.checkpoint_state;
  for (std::size_t i = 0; i < s.size(); ++i)
    bodies.push_back({{"x", vec(s.x[i])},
                      {"q", json::array({s.q[i].w(), s.q[i].x(), s.q[i].y(), s.q[i].z()})},
                      {"v", vec(s.v[i])},
                      {"w", vec(s.w[i])}});
  write_json(file, {{"time", r.checkpoint_time}, {"bodies", bodies}});
}

VtkWriter::VtkWriter(std::filesystem::path dir, const DemSystem& system)
    : dir_(std::move(dir)), system_(system) {
  std::filesystem::create_directories(dir_);
}

void VtkWriter::write_frame(const State& s, double t, int frame) {
  const std::string name = fmt::format("fibers_{:05d}.vtk", frame);
  auto out = fmt::output_file((dir_ / name).string());
  std::size_t points = 0;
  for (const FiberRecord& f : system_.fibers()) points += static_cast<std::size_t>(f.elements) + 1;
  out.print("# vtk DataFile Version 3.0\nfiberdem t = {:.9g} s\nASCII\nDATASET POLYDATA\n", t);
  out.print("POINTS {} double\n", points);
  for (const FiberRecord& f : system_.fibers()) {
    const auto b0 = static_cast<std::size_t>(f.start_body());
    const Vec3 p0 = s.x[b0] + s.q[b0].normalized() * f.start_anchor();
    out.print("{} {} {}\n", p0.x(), p0.y(), p0.z());
    for (int e = 0; e < f.elements; ++e) {
      const auto b = static_cast<std::size_t>(f.first_body + e);
      const Vec3 p = s.x[b] + s.q[b].normalized() * f.element_end(e);
      out.print("{} {} {}\n", p.x(), p.y(), p.z());
    }
  }
  out.print("LINES {} {}\n", system_.fibers().size(), points + system_.fibers().size());
  std::size_t next = 0;
  for (const FiberRecord& f : system_.fibers()) {
    out.print("{}", f.elements + 1);
    for (int k = 0; k <= f.elements; ++k) out.print(" {}", next++);
    out.print("\n");
  }
  out.print("POINT_DATA {}\nSCALARS radius double 1\nLOOKUP_TABLE default\n", points);
  for (const FiberRecord& f : system_.fibers())
    for (int k = 0; k <= f.elements; ++k) out.print("{}\n", f.radius);
  frames_.emplace_back(t, name);
}

void VtkWriter::finish() {
  auto out = fmt::output_file((dir_ / "fibers.pvd").string());
  out.print(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
  for (const auto& [t, name] : frames_)
    out.print("  <DataSet timestep=\"{:.9g}\" file=\"{}\"/>\n", t, name);
  out.print("</Collection>\n</VTKFile>\n");
}

}  // namespace fiberdem
