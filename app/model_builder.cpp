#include "model_builder.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "model/fiber_builder.hpp"

namespace fiberdem {

IntegratorSettings integrator_settings(const IntegratorSpec& spec) {
  IntegratorSettings s;
  s.method = spec.method;
  s.linear_solver = spec.linear_solver;
  s.linear_solver_options = spec.petsc_options;
  s.rtol = spec.rtol;
  s.atol_position = spec.atol.position;
  s.atol_orientation = spec.atol.orientation;
  s.atol_velocity = spec.atol.velocity;
  s.atol_angular_velocity = spec.atol.angular_velocity;
  s.dt = spec.dt;
  s.safety = spec.safety;
  s.step_policy.contact_fraction = spec.contact_fraction;
  s.implicit_bonds =
      spec.implicit_bonds == "always" ? ImplicitBonds::always : ImplicitBonds::automatic;
  s.max_step = spec.max_step;
  s.order = spec.order;
  return s;
}

namespace {

ContactMaterial contact_material(const MaterialSpec& m) {
  return {m.youngs_modulus, m.poisson_ratio, m.restitution, m.friction};
}

/// Spheres and plates become bodies; fixed planes and cylinders static walls; every body gets a
/// contact shape. Without spheres, planes or cylinders there is no contact model (a single
/// fiber cannot touch itself: bonded neighbours are excluded).
void add_contact_bodies(const CaseSpec& spec, BuiltModel& built) {
  DemSystem& sys = *built.system;
  const bool bed = spec.fibers.size() > 1;
  if (spec.spheres.empty() && spec.planes.empty() && spec.cylinders.empty() && !bed) return;

  std::vector<std::string> names;
  std::vector<ContactMaterial> materials;
  for (const auto& [name, m] : spec.materials) {
    names.push_back(name);
    materials.push_back(contact_material(m));
  }
  auto material_index = [&](const std::string& name) {
    return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
  };

  std::vector<ContactShape> shapes;
  for (std::size_t f = 0; f < sys.fibers().size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    for (int e = 0; e < rec.elements; ++e) {
      ContactShape shape{ContactShape::Kind::element,
                         rec.radius,
                         0.5 * rec.element_length,
                         Vec3::UnitZ(),
                         material_index(spec.fibers[f].material),
                         static_cast<int>(f),
                         e};
      // End elements: the body origin is the centre of mass, off the axis midpoint.
      shape.centre_offset = rec.axis_midpoint(e).z();
      shapes.push_back(shape);
    }
  }
  for (const SphereSpec& sp : spec.spheres) {
    const double pi = std::numbers::pi;
    const double mass =
        spec.materials.at(sp.material).density * 4.0 / 3.0 * pi * std::pow(sp.radius, 3);
    BodyInertia in;
    in.mass = mass;
    in.moments = Vec3::Constant(0.4 * mass * sp.radius * sp.radius);
    in.motion = sp.fixed ? Motion::fixed : Motion::free;
    const int body = sys.add_body(in, to_vec3(sp.position), Quat::Identity());
    if (!sp.fixed) {
      sys.initial_state().v[body] = to_vec3(sp.velocity);
      sys.initial_state().w[body] = to_vec3(sp.angular_velocity);
    }
    built.sphere_bodies.push_back(body);
    shapes.push_back({ContactShape::Kind::sphere, sp.radius, 0.0, Vec3::UnitZ(),
                      material_index(sp.material), -1, -1});
  }
  std::vector<ContactWall> walls;
  std::vector<std::pair<std::string, int>> plate_bodies, wall_planes;
  for (const PlaneSpec& pl : spec.planes) {
    const Vec3 n = to_vec3(pl.normal).normalized();
    if (pl.mass) {
      BodyInertia in;
      in.mass = *pl.mass;
      in.moments = Vec3::Constant(*pl.mass);  // unused: a plate does not rotate
      in.motion = Motion::along_axis;
      in.axis = n;
      const int body = sys.add_body(in, to_vec3(pl.point), Quat::Identity());
      plate_bodies.emplace_back(pl.name, body);
      shapes.push_back(
          {ContactShape::Kind::plate, 0.0, 0.0, n, material_index(pl.material), -1, -1});
    } else {
      ContactWall w;
      w.kind = ContactWall::Kind::plane;
      w.plane = Plane{to_vec3(pl.point), n};
      w.material = material_index(pl.material);
      wall_planes.emplace_back(pl.name, static_cast<int>(walls.size()));
      walls.push_back(w);
      built.wall_labels.push_back(fmt::format("plane '{}'", pl.name));
    }
  }
  for (const CylinderSpec& c : spec.cylinders) {
    ContactWall w;
    w.kind = ContactWall::Kind::cylinder;
    w.cylinder = Cylinder{to_vec3(c.point), to_vec3(c.axis).normalized(), c.radius};
    w.material = material_index(c.material);
    walls.push_back(w);
    built.wall_labels.push_back(fmt::format("cylinder '{}'", c.name));
  }

  // target_normal_forces(): plate bodies in body order, then walls.
  std::size_t plates = plate_bodies.size();
  for (const PlaneSpec& pl : spec.planes) {
    for (std::size_t k = 0; k < plate_bodies.size(); ++k)
      if (plate_bodies[k].first == pl.name) built.plane_targets.emplace_back(pl.name, k);
    for (const auto& [name, w] : wall_planes)
      if (name == pl.name)
        built.plane_targets.emplace_back(pl.name, plates + static_cast<std::size_t>(w));
  }

  built.plate_bodies = plate_bodies;
  ContactSettings settings;
  // The floor speed of resting contacts (ContactSettings::min_normal_speed).
  const double g = to_vec3(spec.run.gravity).norm();
  double r_min = std::numeric_limits<double>::infinity();
  for (const ContactShape& shape : shapes)
    if (shape.kind != ContactShape::Kind::plate) r_min = std::min(r_min, shape.radius);
  if (g > 0.0 && std::isfinite(r_min)) settings.min_normal_speed = std::sqrt(2.0 * g * r_min);
  auto model = std::make_unique<ContactModel>(std::move(shapes), sys.inertia(), std::move(walls),
                                              materials, settings, sys.initial_state());
  built.contacts = model.get();
  sys.set_explicit_model(std::move(model));
}

}  // namespace

BuiltModel build_model(const CaseSpec& spec) {
  BuiltModel built;
  built.system = std::make_unique<DemSystem>();
  DemSystem& sys = *built.system;
  sys.set_gravity(to_vec3(spec.run.gravity));
  sys.set_global_damping(spec.run.global_damping);

  for (const FiberSpec& f : spec.fibers) {
    const MaterialSpec& m = spec.materials.at(f.material);
    FiberMaterial fm;
    fm.density = m.density;
    fm.bond_modulus = m.bond_modulus.value_or(m.youngs_modulus);
    fm.poisson_ratio = m.poisson_ratio;
    fm.bond_damping = m.bond_damping;
    FiberGeometry g;
    g.start = to_vec3(f.start);
    g.end = to_vec3(f.end);
    g.radius = f.radius;
    g.elements = f.elements;
    g.clamp = f.clamp == Clamp::start ? FiberClamp::start
              : f.clamp == Clamp::end ? FiberClamp::end
                                      : FiberClamp::none;
    g.velocity = to_vec3(f.velocity);
    add_fiber(sys, g, fm);
  }

  for (const LoadSpec& l : spec.loads) {
    const FiberRecord& f = sys.fibers().at(static_cast<std::size_t>(l.fiber));
    DeadLoad load;
    const bool at_end = l.at == LoadPoint::end;
    load.body = at_end ? f.tip_body() : f.start_body();
    load.anchor = at_end ? f.tip_anchor() : f.start_anchor();
    load.force = to_vec3(l.force);
    load.moment = to_vec3(l.moment);
    load.ramp = l.ramp;
    sys.add_load(load);
  }

  add_contact_bodies(spec, built);

  built.integrator = integrator_settings(spec.integrator);
  return built;
}

}  // namespace fiberdem
