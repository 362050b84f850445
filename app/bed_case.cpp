#include "app/bed_case.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <set>
#include <stdexcept>
#include <tuple>

namespace fiberdem {

namespace {

Vector3 arr(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

int plate_body(const BuiltModel& model) {
  for (const auto& [name, body] : model.plate_bodies)
    if (name == "source") return body;
  return -1;
}

}  // namespace

std::string wall_material(const PackingSpec& p) {
  return p.wall_material.value_or(p.material);
}

CaseSpec bed_case(const CaseSpec& spec, const Packing& packing, bool with_ball) {
  if (!spec.packing) throw std::logic_error("bed_case: the case has no [packing]");
  const PackingSpec& ps = *spec.packing;
  CaseSpec c = spec;
  c.fibers.clear();
  c.planes.clear();
  c.cylinders.clear();
  c.spheres.clear();
  c.loads.clear();
  for (const PackedFiber& f : packing.fibers) {
    FiberSpec fs;
    fs.material = ps.material;
    fs.radius = f.radius;
    fs.start = arr(f.start);
    fs.end = arr(f.end);
    fs.elements = ps.elements_per_fiber;
    fs.line = ps.line;
    c.fibers.push_back(fs);
  }
  const std::string wall = wall_material(ps);
  PlaneSpec receiver;
  receiver.name = "receiver";
  receiver.point = {0.0, 0.0, packing.floor_z};
  receiver.normal = {0.0, 0.0, 1.0};
  receiver.material = wall;
  c.planes.push_back(receiver);
  if (packing.plate) {
    PlaneSpec source;
    source.name = "source";
    source.point = {0.0, 0.0, packing.plate->z};
    source.normal = {0.0, 0.0, -1.0};
    source.material = wall;
    source.mass = packing.plate->mass;
    c.planes.push_back(source);
  }
  CylinderSpec container;
  container.name = "container";
  container.point = {0.0, 0.0, packing.floor_z};
  container.axis = {0.0, 0.0, 1.0};
  container.radius = packing.container_radius;
  container.material = wall;
  c.cylinders.push_back(container);
  if (with_ball) {
    if (!spec.impact || !packing.plate)
      throw std::logic_error("bed_case: a ball needs [impact] and a source plate");
    const ImpactSpec& im = *spec.impact;
    SphereSpec ball;
    ball.material = im.ball_material;
    ball.radius = 0.5 * im.ball_diameter;
    ball.position = {0.0, 0.0, packing.plate->z + im.ball_gap + ball.radius};
    ball.velocity = {0.0, 0.0, -im.ball_speed};
    c.spheres.push_back(ball);
  }
  return c;
}

std::vector<int> packing_to_model_bodies(const Packing& packing, const BuiltModel& model) {
  const DemSystem& sys = *model.system;
  if (sys.fibers().size() != packing.fibers.size())
    throw std::logic_error("packing_to_model_bodies: fiber counts differ");
  std::vector<int> map;
  for (std::size_t f = 0; f < packing.fibers.size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    if (static_cast<std::size_t>(rec.elements) != packing.fibers[f].bodies.size() &&
        !packing.fibers[f].bodies.empty())
      throw std::runtime_error(fmt::format(
          "packing fiber {} has {} elements, the case's [packing] elements_per_fiber gives {}", f,
          packing.fibers[f].bodies.size(), rec.elements));
    for (int e = 0; e < rec.elements; ++e) map.push_back(rec.first_body + e);
  }
  if (packing.plate) map.push_back(plate_body(model));
  return map;
}

void apply_packing(const Packing& packing, BuiltModel& model) {
  DemSystem& sys = *model.system;
  State& s = sys.initial_state();
  const std::vector<int> map = packing_to_model_bodies(packing, model);
  std::size_t k = 0;  // packing body
  for (std::size_t f = 0; f < packing.fibers.size(); ++f) {
    const std::vector<BodyState>& bodies = packing.fibers[f].bodies;
    if (bodies.empty()) {  // a fiber just placed: the model's straight rest state
      k += static_cast<std::size_t>(sys.fibers()[f].elements);
      continue;
    }
    for (const BodyState& b : bodies) {
      const auto i = static_cast<std::size_t>(map[k++]);
      s.x[i] = b.x;
      s.q[i] = b.q;
      s.v[i] = b.v;
      s.w[i] = b.w;
    }
  }
  if (packing.plate) {
    const auto i = static_cast<std::size_t>(map[k]);
    s.x[i] = Vec3(0.0, 0.0, packing.plate->z);
    s.v[i] = Vec3(0.0, 0.0, packing.plate->vz);
  }
  if (!model.contacts) return;
  // The packing's state is the integrator's (dense) output at the end of settling, within one
  // step of the last commit that the records come from: a point that closed or opened in
  // between has no record or a record that does not touch. Records are kept for the points
  // that touch at the saved state; the others are dropped (new points start with a zero
  // spring). At rest the difference is nil.
  std::set<std::tuple<int, int, int>> touching;
  for (const ContactForceSample& c : model.contacts->contact_forces(0.0, s))
    touching.emplace(c.body_a, c.body_b, c.slot);
  std::vector<SavedContact> contacts;
  for (SavedContact c : packing.contacts) {
    c.body_a = map.at(static_cast<std::size_t>(c.body_a));
    if (c.body_b >= 0) c.body_b = map.at(static_cast<std::size_t>(c.body_b));
    c.t = std::min(c.t, 0.0);
    if (touching.contains({c.body_a, c.body_b, c.slot})) contacts.push_back(c);
  }
  model.contacts->restore_history(contacts, s);
}

void store_state(const BuiltModel& model, const State& s, double t_end, Packing& packing) {
  const DemSystem& sys = *model.system;
  const std::vector<int> map = packing_to_model_bodies(packing, model);
  std::vector<int> inverse(s.size(), -1);
  for (std::size_t k = 0; k < map.size(); ++k)
    if (map[k] >= 0) inverse[static_cast<std::size_t>(map[k])] = static_cast<int>(k);
  for (std::size_t f = 0; f < packing.fibers.size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    PackedFiber& pf = packing.fibers[f];
    pf.bodies.resize(static_cast<std::size_t>(rec.elements));
    for (int e = 0; e < rec.elements; ++e) {
      const auto i = static_cast<std::size_t>(rec.first_body + e);
      pf.bodies[static_cast<std::size_t>(e)] = {s.x[i], s.q[i], s.v[i], s.w[i]};
    }
  }
  if (packing.plate) {
    const auto i = static_cast<std::size_t>(map.back());
    packing.plate->z = s.x[i].z();
    packing.plate->vz = s.v[i].z();
  }
  packing.contacts.clear();
  if (!model.contacts) return;
  for (SavedContact c : model.contacts->saved_history()) {
    const int a = inverse.at(static_cast<std::size_t>(c.body_a));
    const int b = c.body_b >= 0 ? inverse.at(static_cast<std::size_t>(c.body_b)) : c.body_b;
    if (a < 0 || (c.body_b >= 0 && b < 0)) continue;  // the ball's contacts are not the bed's
    c.body_a = a;
    c.body_b = b;
    c.t -= t_end;
    packing.contacts.push_back(c);
  }
}

}  // namespace fiberdem
