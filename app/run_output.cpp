#include "run_output.hpp"

#include "app/json_files.hpp"
#include "app/spec_json.hpp"
#include "integrators/rank_group.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

#ifndef FIBERDEM_VERSION
#define FIBERDEM_VERSION "unknown"
#endif

namespace fiberdem {

using nlohmann::json;

namespace {

json finite_or_null(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

void write_json(const std::filesystem::path& file, const json& j) {
  write_file_atomically(file, j.dump(2) + "\n");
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
          {"linear_failures", s.linear_failures},
          {"explicit_substeps", s.explicit_substeps},
          {"explicit_bond_steps", s.explicit_bond_steps},
          {"newton_run_iterations", s.newton_run_iterations},
          {"stability_limited_steps", s.stability_limited_steps},
          {"orientation_rebases", s.orientation_rebases},
          {"run_linearisations", s.run_linearisations},
          {"last_step", s.last_step},
          {"min_step", s.min_step},
          {"max_step", s.max_step},
          {"last_order", s.current_order}};
}

void write_timeseries_csv(const std::filesystem::path& file, const SimulationResult& r) {
  TextFile out(file.string());
  for (std::size_t i = 0; i < r.columns.size(); ++i) out.print("{}{}", i ? "," : "", r.columns[i]);
  out.print("\n");
  for (const auto& row : r.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out.print("{}{:.12g}", i ? "," : "", row[i]);
    out.print("\n");
  }
  out.close();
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
  const auto ranks = process_ranks();
  j["parallel"] = {{"mpi_ranks", ranks ? ranks->size() : 1},
                   {"threads_per_rank", omp_get_max_threads()}};
  j["final_time_s"] = r.final_time;
  j["max_quaternion_norm_drift"] = r.max_quaternion_drift;
  j["energy_scale_J"] = r.energy_scale;
  j["max_energy_balance_over_scale"] = finite_or_null(r.max_energy_imbalance);
  j["max_overlap_over_curvature_radius"] = finite_or_null(r.max_overlap_ratio);
  if (r.failed) j["checkpoint_time_s"] = r.checkpoint_time;
  if (!r.rows.empty()) {
    json final;
    for (std::size_t i = 0; i < r.columns.size(); ++i) final[r.columns[i]] = r.rows.back()[i];
    j["final"] = final;
  }
  for (const auto& [key, value] : extra.items()) j[key] = value;
  write_json(file, j);
}

namespace {

constexpr int kDiscSides = 32;

/// u, v with (u, v, n) a right-handed orthonormal frame, for unit n.
std::pair<Vec3, Vec3> plane_axes(const Vec3& n) {
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = (helper - helper.dot(n) * n).normalized();
  return {u, n.cross(u)};
}

void vtk_header(TextFile& out, const char* what, double t) {
  out.print("# vtk DataFile Version 3.0\nfiberdem {} t = {:.9g} s\nASCII\nDATASET POLYDATA\n", what,
            t);
}

void vtk_scalars(TextFile& out, const char* name, const char* type) {
  out.print("SCALARS {} {} 1\nLOOKUP_TABLE default\n", name, type);
}

}  // namespace

VtkWriter::VtkWriter(std::filesystem::path dir, const DemSystem& system,
                     const ContactModel* contacts)
    : dir_(std::move(dir)), system_(system), contacts_(contacts) {
  std::filesystem::create_directories(dir_);
  index_bodies();
}

VtkWriter::VtkWriter(std::filesystem::path dir, const BuiltModel& model, const CaseSpec& spec,
                     double plate_radius)
    : dir_(std::move(dir)), system_(*model.system), contacts_(model.contacts) {
  if (spec.spheres.size() != model.sphere_bodies.size())
    throw std::invalid_argument(fmt::format("VtkWriter: the case has {} spheres, the model {}",
                                            spec.spheres.size(), model.sphere_bodies.size()));
  for (std::size_t i = 0; i < spec.spheres.size(); ++i)
    spheres_.push_back({model.sphere_bodies[i], spec.spheres[i].radius});
  std::size_t plate = 0;
  int wall = 0;
  for (const PlaneSpec& pl : spec.planes) {
    Disc d;
    d.name = pl.name;
    if (pl.mass) {
      if (plate >= model.plate_bodies.size() || model.plate_bodies[plate].first != pl.name)
        throw std::invalid_argument("VtkWriter: plate " + pl.name + " is not the model's");
      d.body = model.plate_bodies[plate++].second;
      d.normal = system_.inertia().at(static_cast<std::size_t>(d.body)).axis.normalized();
    } else {
      d.wall = wall++;
      d.point = to_vec3(pl.point);
      d.normal = to_vec3(pl.normal).normalized();
    }
    discs_.push_back(d);
  }
  if (plate != model.plate_bodies.size())
    throw std::invalid_argument(fmt::format("VtkWriter: the case has {} plates, the model {}",
                                            plate, model.plate_bodies.size()));
  if (plate_radius < 0.0) throw std::invalid_argument("VtkWriter: plate_radius < 0");
  plate_radius_ = plate_radius > 0.0        ? plate_radius
                  : !spec.cylinders.empty() ? spec.cylinders.front().radius
                                            : 0.03;
  std::filesystem::create_directories(dir_);
  index_bodies();
}

void VtkWriter::index_bodies() {
  const std::size_t n = system_.body_count();
  element_of_body_.assign(n, -1);
  sphere_of_body_.assign(n, -1);
  disc_of_body_.assign(n, -1);
  int cell = 0;
  for (const FiberRecord& f : system_.fibers())
    for (int e = 0; e < f.elements; ++e)
      element_of_body_.at(static_cast<std::size_t>(f.first_body + e)) = cell++;
  element_count_ = static_cast<std::size_t>(cell);
  for (std::size_t i = 0; i < spheres_.size(); ++i)
    sphere_of_body_.at(static_cast<std::size_t>(spheres_[i].body)) = static_cast<int>(i);
  for (std::size_t k = 0; k < discs_.size(); ++k) {
    const Disc& d = discs_[k];
    if (d.body >= 0) {
      disc_of_body_.at(static_cast<std::size_t>(d.body)) = static_cast<int>(k);
    } else {
      const auto w = static_cast<std::size_t>(d.wall);
      if (disc_of_wall_.size() <= w) disc_of_wall_.resize(w + 1, -1);
      disc_of_wall_[w] = static_cast<int>(k);
    }
  }
}

void VtkWriter::write_frame(const State& s, double t, int frame) {
  std::vector<double> element_force(element_count_, 0.0);
  std::vector<double> sphere_force(spheres_.size(), 0.0);
  std::vector<double> disc_force(discs_.size(), 0.0);
  if (contacts_) {
    auto add = [&](int body, double f) {
      if (body < 0) {
        const auto w = static_cast<std::size_t>(-1 - body);
        if (w < disc_of_wall_.size() && disc_of_wall_[w] >= 0)
          disc_force[static_cast<std::size_t>(disc_of_wall_[w])] += f;
        return;
      }
      const auto b = static_cast<std::size_t>(body);
      if (b >= element_of_body_.size()) return;
      if (element_of_body_[b] >= 0)
        element_force[static_cast<std::size_t>(element_of_body_[b])] += f;
      else if (sphere_of_body_[b] >= 0)
        sphere_force[static_cast<std::size_t>(sphere_of_body_[b])] += f;
      else if (disc_of_body_[b] >= 0)
        disc_force[static_cast<std::size_t>(disc_of_body_[b])] += f;
    };
    for (const ContactForceSample& c : contacts_->contact_forces(t, s)) {
      add(c.body_a, c.normal_force);
      add(c.body_b, c.normal_force);
    }
  }
  write_fibers(s, t, frame, element_force);
  if (!spheres_.empty()) write_spheres(s, t, frame, sphere_force);
  if (!discs_.empty()) write_plates(s, t, frame, disc_force);
  frames_.emplace_back(t, frame);
}

void VtkWriter::write_fibers(const State& s, double t, int frame,
                             const std::vector<double>& element_force) const {
  TextFile out((dir_ / fmt::format("fibers_{:05d}.vtk", frame)).string());
  const std::size_t cells = element_count_;
  const auto& fibers = system_.fibers();
  vtk_header(out, "fibers", t);
  out.print("POINTS {} double\n", 2 * cells);
  for (const FiberRecord& f : fibers)
    for (int e = 0; e < f.elements; ++e) {
      const auto b = static_cast<std::size_t>(f.first_body + e);
      const Quat q = s.q[b].normalized();
      const Vec3 p0 = s.x[b] + q * f.element_start(e);
      const Vec3 p1 = s.x[b] + q * f.element_end(e);
      out.print("{} {} {}\n{} {} {}\n", p0.x(), p0.y(), p0.z(), p1.x(), p1.y(), p1.z());
    }
  out.print("LINES {} {}\n", cells, 3 * cells);
  for (std::size_t k = 0; k < cells; ++k) out.print("2 {} {}\n", 2 * k, 2 * k + 1);

  out.print("POINT_DATA {}\n", 2 * cells);
  vtk_scalars(out, "radius", "double");
  for (const FiberRecord& f : fibers)
    for (int e = 0; e < f.elements; ++e) out.print("{}\n{}\n", f.radius, f.radius);
  vtk_scalars(out, "fiber", "int");
  for (std::size_t i = 0; i < fibers.size(); ++i)
    for (int e = 0; e < fibers[i].elements; ++e) out.print("{}\n{}\n", i, i);

  out.print("CELL_DATA {}\n", cells);
  vtk_scalars(out, "fiber", "int");
  for (std::size_t i = 0; i < fibers.size(); ++i)
    for (int e = 0; e < fibers[i].elements; ++e) out.print("{}\n", i);
  vtk_scalars(out, "element", "int");
  for (const FiberRecord& f : fibers)
    for (int e = 0; e < f.elements; ++e) out.print("{}\n", e);
  vtk_scalars(out, "contact_force", "double");
  for (double force : element_force) out.print("{}\n", force);
  vtk_scalars(out, "speed", "double");
  for (const FiberRecord& f : fibers)
    for (int e = 0; e < f.elements; ++e)
      out.print("{}\n", s.v[static_cast<std::size_t>(f.first_body + e)].norm());
  out.close();
}

void VtkWriter::write_spheres(const State& s, double t, int frame,
                              const std::vector<double>& sphere_force) const {
  TextFile out((dir_ / fmt::format("spheres_{:05d}.vtk", frame)).string());
  const std::size_t n = spheres_.size();
  vtk_header(out, "spheres", t);
  out.print("POINTS {} double\n", n);
  for (const Sphere& sp : spheres_) {
    const Vec3& x = s.x[static_cast<std::size_t>(sp.body)];
    out.print("{} {} {}\n", x.x(), x.y(), x.z());
  }
  out.print("VERTICES {} {}\n", n, 2 * n);
  for (std::size_t i = 0; i < n; ++i) out.print("1 {}\n", i);
  out.print("POINT_DATA {}\n", n);
  vtk_scalars(out, "radius", "double");
  for (const Sphere& sp : spheres_) out.print("{}\n", sp.radius);
  vtk_scalars(out, "speed", "double");
  for (const Sphere& sp : spheres_)
    out.print("{}\n", s.v[static_cast<std::size_t>(sp.body)].norm());
  vtk_scalars(out, "contact_force", "double");
  for (double force : sphere_force) out.print("{}\n", force);
  out.close();
}

void VtkWriter::write_plates(const State& s, double t, int frame,
                             const std::vector<double>& disc_force) const {
  TextFile out((dir_ / fmt::format("plates_{:05d}.vtk", frame)).string());
  const std::size_t n = discs_.size();
  vtk_header(out, "plates", t);
  out.print("POINTS {} double\n", n * kDiscSides);
  for (const Disc& d : discs_) {
    const Vec3 centre = d.body >= 0 ? s.x[static_cast<std::size_t>(d.body)] : d.point;
    const auto [u, v] = plane_axes(d.normal);
    for (int k = 0; k < kDiscSides; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / kDiscSides;
      const Vec3 p = centre + plate_radius_ * (std::cos(phi) * u + std::sin(phi) * v);
      out.print("{} {} {}\n", p.x(), p.y(), p.z());
    }
  }
  out.print("POLYGONS {} {}\n", n, n * (kDiscSides + 1));
  for (std::size_t i = 0; i < n; ++i) {
    out.print("{}", kDiscSides);
    for (int k = 0; k < kDiscSides; ++k) out.print(" {}", i * kDiscSides + k);
    out.print("\n");
  }
  out.print("CELL_DATA {}\n", n);
  vtk_scalars(out, "plate", "int");
  for (std::size_t i = 0; i < n; ++i) out.print("{}\n", i);
  vtk_scalars(out, "normal_force", "double");
  for (double force : disc_force) out.print("{}\n", force);
  out.close();
}

void VtkWriter::write_collection(const std::string& series, const std::string& comment) const {
  TextFile out((dir_ / (series + ".pvd")).string());
  out.print("<?xml version=\"1.0\"?>\n");
  if (!comment.empty()) out.print("<!-- {} -->\n", comment);
  out.print("<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
  for (const auto& [t, frame] : frames_)
    out.print("  <DataSet timestep=\"{:.9g}\" file=\"{}_{:05d}.vtk\"/>\n", t, series, frame);
  out.print("</Collection>\n</VTKFile>\n");
  // ParaView's .pvd reader takes XML datasets only; its file-series format (ParaView >= 5.5)
  // takes any reader, so <series>.vtk.series is the one to open for these legacy files.
  json files = json::array();
  for (const auto& [t, frame] : frames_)
    files.push_back({{"name", fmt::format("{}_{:05d}.vtk", series, frame)}, {"time", t}});
  write_json(dir_ / (series + ".vtk.series"),
             {{"file-series-version", "1.0"}, {"files", std::move(files)}});
  out.close();
}

int VtkWriter::adopt_frames(const std::filesystem::path& from, const std::vector<double>& times) {
  std::vector<std::string> series{"fibers"};
  if (!spheres_.empty()) series.emplace_back("spheres");
  if (!discs_.empty()) series.emplace_back("plates");
  int missing = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const int frame = static_cast<int>(k);
    bool whole = true;
    for (const std::string& name : series) {
      const std::string file = fmt::format("{}_{:05d}.vtk", name, frame);
      std::error_code ec;
      std::filesystem::copy_file(from / file, dir_ / file,
                                 std::filesystem::copy_options::overwrite_existing, ec);
      whole = whole && !ec;
    }
    if (whole)
      frames_.emplace_back(times[k], frame);
    else
      ++missing;
  }
  return missing;
}

void VtkWriter::finish() {
  write_collection("fibers", "");
  if (!spheres_.empty()) write_collection("spheres", "");
  if (discs_.empty()) return;
  TextFile legend((dir_ / "plates.txt").string());
  legend.print("# plate (cell data of plates_NNNNN.vtk) name kind\n");
  std::string comment = "cell data plate:";
  for (std::size_t i = 0; i < discs_.size(); ++i) {
    const char* kind = discs_[i].body >= 0 ? "plate" : "fixed";
    legend.print("{} {} {}\n", i, discs_[i].name, kind);
    comment += fmt::format(" {} = {} ({});", i, discs_[i].name, kind);
  }
  legend.close();
  for (std::size_t at = comment.find("--"); at != std::string::npos; at = comment.find("--"))
    comment[at + 1] = '_';  // "--" may not appear in an XML comment
  write_collection("plates", comment);
}

}  // namespace fiberdem
