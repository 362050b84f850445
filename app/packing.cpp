#include "app/packing.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>
#include <random>

#include "app/bed_case.hpp"
#include "app/fiber_placement.hpp"
#include "app/model_builder.hpp"
#include "app/packing_metrics.hpp"
#include "app/spec_json.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

/// The material with its name (the packing file's inputs).
json named_material_json(const MaterialSpec& m) {
  json j = material_json(m);
  j["name"] = m.name;
  return j;
}

/// What one settling stage reached.
struct StageResult {
  double t = 0.0;
  State state;
  bool at_rest = false;
  double kinetic = 0.0, kinetic_target = 0.0;
  double net_force = 0.0, weight = 0.0;  ///< N; net vertical force on the moving bodies
  SolverStats stats;
  std::string error;  ///< the integrator failed (the state is its last good one)
};

/// Net vertical force (N) on the bodies that move: gravity, bonds, contacts, damping.
double net_vertical_force(const DemSystem& sys, double t, const State& s) {
  Forces f;
  sys.implicit_forces(t, s, f);
  sys.explicit_forces(t, s, f);
  double net = 0.0;
  for (std::size_t b = 0; b < s.size(); ++b) {
    Vec3 force = f.force[b], torque = f.torque[b];
    constrain(sys.inertia()[b], force, torque);
    net += force.z();
  }
  return net;
}

std::string stage_state(const StageResult& r, double tolerance) {
  return fmt::format(
      "kinetic energy {:.3g} J (rest below {:.3g} J), net vertical force {:.3g} N = {:.3g} of the "
      "weight (rest below {:g})",
      r.kinetic, r.kinetic_target, r.net_force, std::abs(r.net_force) / r.weight, tolerance);
}

StageResult settle(BuiltModel& model, const PackingSpec& ps, const std::string& stage,
                   std::ostream* progress) {
  using clock = std::chrono::steady_clock;
  const auto wall0 = clock::now();
  DemSystem& sys = *model.system;
  auto integ = make_integrator(model.integrator, sys, sys.initial_state(), 0.0);
  StageResult r;
  double mass = 0.0;
  for (const BodyInertia& in : sys.inertia())
    if (in.motion != Motion::fixed) mass += in.mass;
  const double g = sys.gravity().norm();
  r.weight = mass * g;
  r.kinetic_target = ps.rest_kinetic_fraction * mass * g * ps.fiber_diameter;
  double last_kinetic = -1.0, rate = 0.0;
  auto last_report = wall0;
  while (integ->time() < ps.max_time * (1.0 - 1e-12)) {
    const double t_next = std::min(ps.max_time, integ->time() + ps.check_interval);
    try {
      integ->advance_to(t_next);
    } catch (const IntegrationError& e) {
      r.error = fmt::format("packing stage '{}': {} integrator failed at t = {:.6g} s: {}", stage,
                            integ->name(), e.t, e.what());
      break;
    }
    const State& s = integ->state();
    r.kinetic = kinetic_energy(s, sys.inertia());
    // Falling from the insertion height gives at most M g height: much more is an instability.
    if (!(r.kinetic <= 10.0 * mass * g * ps.height)) {
      r.error = fmt::format(
          "packing stage '{}': kinetic energy {:.4g} J at t = {:.6g} s exceeds 10 x M g height = "
          "{:.4g} J: the settling is unstable",
          stage, r.kinetic, integ->time(), 10.0 * mass * g * ps.height);
      break;
    }
    r.net_force = net_vertical_force(sys, integ->time(), s);
    if (last_kinetic > 0.0 && r.kinetic > 0.0 && r.kinetic < last_kinetic)
      rate = std::log(last_kinetic / r.kinetic) / ps.check_interval;
    last_kinetic = r.kinetic;
    r.at_rest =
        r.kinetic < r.kinetic_target && std::abs(r.net_force) < ps.rest_force_tolerance * r.weight;
    const auto now = clock::now();
    if (progress && (r.at_rest || std::chrono::duration<double>(now - last_report).count() > 2.0)) {
      const double wall = std::chrono::duration<double>(now - wall0).count();
      std::string eta = "ETA unknown (not decaying yet)";
      if (rate > 0.0 && r.kinetic > r.kinetic_target) {
        const double sim =
            std::min(std::log(r.kinetic / r.kinetic_target) / rate, ps.max_time - integ->time());
        eta = fmt::format("ETA ~{:.0f} s", sim * wall / integ->time());
      } else if (r.kinetic <= r.kinetic_target) {
        eta = "kinetic energy at rest";
      }
      *progress << fmt::format(
          "[fiberdem pack] {}: t = {:.4g} s (max {:g}), kinetic {:.3g} J (rest < {:.3g}), net "
          "force/weight {:.2g}, wall {:.1f} s, {}, steps {}\n",
          stage, integ->time(), ps.max_time, r.kinetic, r.kinetic_target,
          std::abs(r.net_force) / r.weight, wall, eta, integ->stats().steps);
      progress->flush();
      last_report = now;
    }
    if (r.at_rest) break;
  }
  r.t = integ->time();
  r.state = integ->state();
  r.stats = integ->stats();
  return r;
}

json stage_json(const std::string& name, const StageResult& r) {
  return {{"stage", name},
          {"time_s", r.t},
          {"steps", r.stats.steps},
          {"kinetic_J", r.kinetic},
          {"kinetic_target_J", r.kinetic_target},
          {"net_vertical_force_N", r.net_force},
          {"weight_N", r.weight}};
}

/// Highest point of the fibers (m).
double bed_top(const DemSystem& sys, const State& s) {
  double top = -std::numeric_limits<double>::infinity();
  for (const WorldCapsule& c : element_capsules(sys, s))
    top = std::max(top, std::max(c.a.z(), c.b.z()) + c.radius);
  return top;
}

}  // namespace

json packing_inputs(const CaseSpec& spec) {
  const PackingSpec& p = *spec.packing;
  json j;
  j["packing"] = packing_json(p, spec.integrator.contact_fraction);
  j["fiber_material"] = named_material_json(spec.materials.at(p.material));
  j["wall_material"] = named_material_json(spec.materials.at(wall_material(p)));
  j["gravity"] = {spec.run.gravity[0], spec.run.gravity[1], spec.run.gravity[2]};
  j["seed"] = spec.run.seed;
  // Recorded, not checked: a bed settled with one method may be run with another.
  j["integrator"] = {{"method", spec.integrator.method}, {"rtol", spec.integrator.rtol}};
  return j;
}

json checked_packing_inputs(const CaseSpec& spec) {
  json j = packing_inputs(spec);
  j.erase("integrator");
  for (const char* section : {"fiber_material", "wall_material"}) j[section].erase("name");
  return j;
}

void check_packing_inputs(const Packing& packing, const CaseSpec& spec, const std::string& file) {
  const json want = packing_inputs(spec);
  for (const char* section : {"packing", "fiber_material", "wall_material"}) {
    const json& have = packing.inputs.value(section, json::object());
    for (const auto& [key, value] : want.at(section).items()) {
      if (key == "name") continue;
      if (!have.contains(key) || have.at(key) != value)
        throw std::runtime_error(
            fmt::format("{}: the packing was made with {}.{} = {}, the case has {}: pack this case "
                        "(`fiberdem pack`) or point [bed] file at a matching packing",
                        file, section, key, have.contains(key) ? have.at(key).dump() : "nothing",
                        value.dump()));
    }
  }
  for (const char* key : {"gravity", "seed"})
    if (packing.inputs.value(key, json()) != want.at(key))
      throw std::runtime_error(fmt::format("{}: the packing was made with {} = {}, the case has {}",
                                           file, key, packing.inputs.value(key, json()).dump(),
                                           want.at(key).dump()));
}

Packing make_packing(const CaseSpec& spec, std::ostream* progress) {
  const PackingSpec& ps = *spec.packing;
  const Vector3& g = spec.run.gravity;
  if (g[0] != 0.0 || g[1] != 0.0 || !(g[2] < 0.0))
    throw std::runtime_error(fmt::format(
        "{}: [run] gravity: packing needs gravity along -z (the container axis), got [{}, {}, {}]",
        spec.source, g[0], g[1], g[2]));
  const double r = 0.5 * ps.fiber_diameter;
  const double axis_length = (ps.aspect_ratio - 1.0) * ps.fiber_diameter;
  if (!(axis_length > 0.0))
    throw std::runtime_error(fmt::format("{}:{}: [packing] aspect_ratio: must be > 1 (got {})",
                                         spec.source, ps.line, ps.aspect_ratio));

  Packing p;
  p.inputs = packing_inputs(spec);
  p.container_radius = ps.container_radius;
  p.floor_z = 0.0;
  std::mt19937_64 rng(static_cast<std::uint64_t>(spec.run.seed));
  const FiberPlacement placement{ps.count,      ps.elements_per_fiber, r,
                                 axis_length,   ps.container_radius,   ps.height,
                                 ps.max_overlap};
  std::vector<PlacedFiber> placed;
  try {
    placed = place_random_fibers(placement, rng);
  } catch (const std::runtime_error&) {
    throw std::runtime_error(fmt::format(
        "{}:{}: [packing]: cannot place {} fibers of length {:g} m without overlap in a "
        "container of radius {:g} m up to height {:g} m: raise height (or container_radius)",
        spec.source, ps.line, ps.count, ps.aspect_ratio * ps.fiber_diameter, ps.container_radius,
        ps.height));
  }
  for (const PlacedFiber& f : placed) p.fibers.push_back({f.start, f.end, r, {}});
  if (progress)
    *progress << fmt::format(
        "[fiberdem pack] {}: {} fibers (AR {:g}, d {:g} m, {} elements) placed in R = {:g} m up to "
        "z = {:g} m (seed {})\n",
        spec.source, ps.count, ps.aspect_ratio, ps.fiber_diameter, ps.elements_per_fiber,
        ps.container_radius, ps.height, spec.run.seed);

  json stages = json::array();
  auto run_stage = [&](const std::string& name) {
    CaseSpec c = bed_case(spec, p, false);
    c.run.global_damping = ps.settle_damping;
    c.integrator.contact_fraction = ps.contact_fraction.value_or(c.integrator.contact_fraction);
    BuiltModel model = build_model(c);
    apply_packing(p, model);
    StageResult result = settle(model, ps, name, progress);
    // The state is the integrator's dense output at the check time, a fraction of a step before
    // the last commit of the contacts: commit them at that state, so that the saved records
    // (touching points, springs, times <= 0) are those of the saved state.
    if (model.contacts) model.contacts->commit_step(result.t, 0.0, result.state);
    store_state(model, result.state, result.t, p);
    p.time += result.t;
    stages.push_back(stage_json(name, result));
    if (!result.error.empty()) throw PackingError(spec.source + ": " + result.error, p);
    if (!result.at_rest)
      throw PackingError(
          fmt::format("{}: packing stage '{}' did not come to rest within [packing] max_time = "
                      "{:g} s: {}; raise max_time or settle_damping",
                      spec.source, name, ps.max_time, stage_state(result, ps.rest_force_tolerance)),
          p);
    return std::pair(std::move(model), std::move(result));
  };

  auto [model, result] = run_stage("fibers");
  if (ps.plate_mass > 0.0) {
    // The plate's face starts a hair above the highest fiber point and settles onto the bed.
    const double top = bed_top(*model.system, result.state);
    p.plate = PackedPlate{ps.plate_mass, top + 1e-3 * ps.fiber_diameter, 0.0};
    std::tie(model, result) = run_stage("plate");
  }
  p.report = packing_report(model, result.state, result.t, p.container_radius, p.floor_z,
                            p.plate ? std::optional<double>(p.plate->z) : std::nullopt);
  p.report["settling"] = stages;
  p.report["settling_time_s"] = p.time;
  return p;
}

}  // namespace fiberdem
