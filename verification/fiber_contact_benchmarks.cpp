#include "verification/fiber_contact_benchmarks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "app/model_builder.hpp"
#include "app/simulation.hpp"

namespace fiberdem::verification {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string> kAllMethods{"explicit", "cvode", "ida", "arkode", "imex"};

constexpr double kRestitution = 0.5;
constexpr double kRestitutionTolerance = 0.01;  ///< relative, the issue's "within 1 %"
constexpr double kWeightTolerance = 0.003;      ///< plane force / weight
/// Kinetic energy left after settling, relative to weight x radius (the issue measured 4e-9 on
/// the single-point contact, which never settles).
constexpr double kSettledEnergy = 1e-14;

/// The fiber of the measurements: r = 0.5 mm, rho = 1000, contact E = 1e9 Pa.
struct FiberMat {
  double radius = 0.5e-3, density = 1000.0, E = 1e9, nu = 0.3, e = kRestitution, mu = 0.3;
  double beta = 0.0;
};

CaseSpec base_spec(const FiberMat& f, double bond_modulus) {
  CaseSpec spec;
  spec.source = "fiberdem verify";
  spec.run.gravity = {0.0, 0.0, 0.0};
  MaterialSpec m;
  m.name = "fiber";
  m.density = f.density;
  m.youngs_modulus = f.E;
  m.poisson_ratio = f.nu;
  m.restitution = f.e;
  m.friction = f.mu;
  m.bond_modulus = bond_modulus;
  m.bond_damping = f.beta;
  spec.materials[m.name] = m;
  // A rigid wall that leaves the fiber's restitution and friction (mixing: min of the two).
  MaterialSpec w;
  w.name = "rigid";
  w.density = 1.0;
  w.youngs_modulus = 1e20;
  w.poisson_ratio = 0.3;
  w.restitution = 1.0;
  w.friction = 1e3;
  spec.materials[w.name] = w;
  return spec;
}

FiberSpec straight_fiber(const FiberMat& f, const Vec3& start, const Vec3& end, int elements,
                         const Vec3& v = Vec3::Zero()) {
  FiberSpec s;
  s.material = "fiber";
  s.radius = f.radius;
  s.start = {start.x(), start.y(), start.z()};
  s.end = {end.x(), end.y(), end.z()};
  s.elements = elements;
  s.velocity = {v.x(), v.y(), v.z()};
  return s;
}

PlaneSpec floor_plane(double z = 0.0) {
  PlaneSpec p;
  p.name = "floor";
  p.point = {0.0, 0.0, z};
  p.normal = {0.0, 0.0, 1.0};
  p.material = "rigid";
  return p;
}

/// Hertz contact time of a sphere of radius R and mass m on a rigid wall at speed v, s.
double hertz_time(const FiberMat& f, double R, double m, double v) {
  const double E_star = f.E / (1.0 - f.nu * f.nu);
  return 2.8682657 * std::pow(m * m / (R * E_star * E_star * v), 0.2);
}

/// Implicit tolerances scaled to the impact (as the contact benchmarks): a tight relative one,
/// positions to 1e-4 of the overlap scale, velocities to 2e-8 of the impact speed.
void set_method(CaseSpec& spec, const std::string& method, double overlap, double speed,
                double radius) {
  spec.integrator.method = method;
  if (method == "explicit") return;
  spec.integrator.rtol = 1e-6;
  spec.integrator.atol.position = 1e-4 * overlap;
  spec.integrator.atol.orientation = 1e-4 * overlap / radius;
  spec.integrator.atol.velocity = 2e-8 * speed;
  spec.integrator.atol.angular_velocity = 2e-8 * speed / radius;
}

Vec3 centre_of_mass_velocity(const BuiltModel& model, const State& s, int first, int count) {
  Vec3 p = Vec3::Zero();
  double m = 0.0;
  for (int i = first; i < first + count; ++i) {
    const double mi = model.system->inertia()[static_cast<std::size_t>(i)].mass;
    p += mi * s.v[static_cast<std::size_t>(i)];
    m += mi;
  }
  return p / m;
}

double max_spin(const State& s, int first, int count) {
  double w = 0.0;
  for (int i = first; i < first + count; ++i)
    w = std::max(w, s.w[static_cast<std::size_t>(i)].norm());
  return w;
}

void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double time_unit,
            std::vector<Check> checks) {
  const bool ok = record_run(runner, key, r, time_unit, checks);
  std::string worst;
  for (const Check& c : checks)
    if (c.criterion == Criterion::error_at_most)
      worst += fmt::format(" {} {:.3e};", c.quantity, c.error);
  runner.progress(fmt::format("verify: {} {} {} n={}:{} {} ({:.2f} s, {} steps)", key.benchmark,
                              key.label, key.method, key.n, worst, ok ? "pass" : "FAIL",
                              r.wall_time, r.stats.steps));
  for (Check& c : checks) runner.report().add_check(std::move(c));
}

struct Job {
  double E_b;
  int elements;
  double param;
  std::string method;
};

/// Every combination of the grid, in a fixed order.
std::vector<Job> jobs_of(const Grid& grid) {
  std::vector<Job> jobs;
  for (double E_b : grid.moduli)
    for (int n : grid.elements)
      for (double p : grid.params)
        for (const std::string& m : grid.methods) jobs.push_back({E_b, n, p, m});
  return jobs;
}

// ---------------------------------------------------------------------------------------------

/// A 20 mm fiber of n elements lying exactly flat (along x) just above a rigid floor, moving
/// down at 0.1 m/s; no gravity. The rebound of its centre of mass over the impact speed must be
/// the input restitution, whatever E_b and n.
void fiber_flat_drop(const Grid& grid, Runner& runner) {
  const std::string name = "fiber_flat_drop";
  const FiberMat f;
  const double L = 20e-3, v = 0.1;
  runner.report().add_note(
      name,
      "A straight fiber (r 0.5 mm, L 20 mm, rho 1000, contact E 1e9 Pa, nu 0.3, e 0.5) dropped "
      "exactly flat at 0.1 m/s onto a rigid plane, no gravity. Asserted: the centre-of-mass "
      "rebound speed over the impact speed equals e within 1 % for every bond modulus E_b and "
      "element count n (the single-point contact gave 0.50 at E_b = 1e2 and 0.65 at 1e10, and "
      "0.66 / 0.65 / 0.61 for 4 / 10 / 20 stiff elements).");
  const std::vector<Job> jobs = jobs_of(grid);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& job = jobs[i];
    const double l = L / job.elements;
    const double m_end = f.density * kPi * f.radius * f.radius * (l + 2.0 / 3.0 * f.radius);
    const double t_c = hertz_time(f, f.radius, m_end, v);
    const double overlap = 2e-6;  // scale of the maximum overlap (about 1 um)
    CaseSpec spec = base_spec(f, job.E_b);
    const double z0 = f.radius + 0.1 * t_c * v;
    spec.fibers.push_back(
        straight_fiber(f, Vec3(0, 0, z0), Vec3(L, 0, z0), job.elements, Vec3(0, 0, -v)));
    spec.planes.push_back(floor_plane());
    spec.run.duration = 2.5 * t_c;
    spec.run.output_interval = spec.run.duration;
    set_method(spec, job.method, overlap, v, f.radius);
    BuiltModel model = build_model(spec);
    const SimulationResult r = simulate(spec, model);
    const RunKey key{name, "flat drop", job.E_b, job.method, job.elements};
    const double e = centre_of_mass_velocity(model, r.final_state, 0, job.elements).z() / v;
    std::vector<Check> checks;
    checks.push_back(relative_check(key, "restitution", e, f.e, kRestitutionTolerance));
    Check spin = make_check(key, "max spin x L/2 / v",
                            max_spin(r.final_state, 0, job.elements) * 0.5 * L / v, 0.0, kNaN, 0.0,
                            Criterion::report_only);
    checks.push_back(spin);
    finish(runner, key, r, t_c, std::move(checks));
  });
}

/// A stiff fiber (E_b 1e10, beta 0.3) lying on a rigid floor under gravity, from zero overlap at
/// rest. After 10 ms the floor carries its weight and it is at rest.
void fiber_resting_on_plane(const Grid& grid, Runner& runner) {
  const std::string name = "fiber_resting_on_plane";
  FiberMat f;
  f.beta = 0.3;
  const double L = 20e-3, g = 9.81, duration = 10e-3;
  runner.report().add_note(
      name,
      fmt::format("A straight fiber (r 0.5 mm, L 20 mm, rho 1000, contact E 1e9 Pa, e 0.5, "
                  "mu 0.3, bond damping 0.3) laid at zero overlap on a rigid floor, at rest, "
                  "under gravity 9.81 m/s^2, for 10 ms. Asserted: the floor force (the "
                  "plane.floor.force column) over the last 2 ms within {} of the weight, and "
                  "the kinetic energy at the end below {:g} x weight x radius. The single-point "
                  "contact read 0.973-0.992 of the weight and kept 3.5e-16 J (4e-9 of W r).",
                  kWeightTolerance, kSettledEnergy));
  const std::vector<Job> jobs = jobs_of(grid);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& job = jobs[i];
    CaseSpec spec = base_spec(f, job.E_b);
    spec.run.gravity = {0.0, 0.0, -g};
    spec.fibers.push_back(
        straight_fiber(f, Vec3(0, 0, f.radius), Vec3(L, 0, f.radius), job.elements));
    spec.planes.push_back(floor_plane());
    spec.run.duration = duration;
    spec.run.output_interval = 0.25e-3;
    // the static overlap (a few nm) sets the tolerances of the implicit methods
    set_method(spec, job.method, 1e-8, 1e-3, f.radius);
    BuiltModel model = build_model(spec);
    const SimulationResult r = simulate(spec, model);
    double weight = 0.0;
    for (int b = 0; b < job.elements; ++b)
      weight += model.system->inertia()[static_cast<std::size_t>(b)].mass * g;
    const RunKey key{name, "stiff fiber at rest", job.E_b, job.method, job.elements};
    std::vector<Check> checks;
    double worst = 0.0;
    if (!r.failed) {
      const std::vector<double> t = r.series("t"), force = r.series("plane.floor.force");
      for (std::size_t k = 0; k < t.size(); ++k)
        if (t[k] >= duration - 2e-3) worst = std::max(worst, std::abs(force[k] / weight - 1.0));
    }
    checks.push_back(make_check(key, "max |floor force / weight - 1|, last 2 ms", worst, 0.0,
                                r.failed ? kNaN : worst, kWeightTolerance));
    const double ke = r.failed ? kNaN : r.series("energy.kinetic").back() / (weight * f.radius);
    checks.push_back(make_check(key, "final kinetic energy / (W r)", ke, 0.0, ke, kSettledEnergy));
    finish(runner, key, r, 1e-3, std::move(checks));
  });
}

/// Two single-element fibers side by side, B approaching A (at rest) along y at 1 m/s, B's
/// axis tilted by `param` rad towards A in the plane of the axes. With contact E = 1e7 Pa the
/// overlap (42 um) is much larger than the tilt's 2 um over the element at 1e-3 rad: the pair
/// is near-parallel at every angle tested and must rebound with e and next to no spin.
void parallel_elements(const Grid& grid, Runner& runner) {
  const std::string name = "parallel_elements";
  FiberMat f;
  f.E = 1e7;
  const double l = 2e-3, v = 1.0;
  const double m = f.density * kPi * f.radius * f.radius * (l + 4.0 / 3.0 * f.radius);
  // pair: R* = r/2, m* = m/2, E* = E/(2 (1 - nu^2)): t_c and delta_max of the Hertz impact
  const double E_star = 0.5 * f.E / (1.0 - f.nu * f.nu), R_star = 0.5 * f.radius, m_star = 0.5 * m;
  const double delta = std::pow(15.0 * m_star * v * v / (16.0 * E_star * std::sqrt(R_star)), 0.4);
  const double t_c = 2.9432752 * delta / v;
  runner.report().add_note(
      name,
      fmt::format("Two free single-element fibers (r 0.5 mm, cylinder 2 mm, rho 1000, contact "
                  "E 1e7 Pa, e 0.5, mu 0.3), B moving at 1 m/s towards A, side by side, B tilted "
                  "by the angle (rad, the case column) in the plane of the two axes. Hertz "
                  "overlap {:.3g} um, contact time {:.3g} us. Asserted: restitution of the "
                  "normal relative velocity within 1 % of e; spin (max |w| l/2 / v) at most "
                  "2 x (l angle / delta_max), the size a real tilt can cause, so none at all "
                  "when parallel. The single-point contact gave e = 0.502 parallel and 0.656 "
                  "at 1e-9 rad, and then the pair spun.",
                  delta * 1e6, t_c * 1e6));
  const std::vector<Job> jobs = jobs_of(grid);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& job = jobs[i];
    const double angle = job.param;
    CaseSpec spec = base_spec(f, job.E_b);
    spec.fibers.push_back(straight_fiber(f, Vec3(-0.5 * l, 0, 0), Vec3(0.5 * l, 0, 0), 1));
    const double y0 = 2.0 * f.radius + 0.1 * t_c * v + 0.5 * l * std::sin(angle);
    const Vec3 half = 0.5 * l * Vec3(std::cos(angle), std::sin(angle), 0.0);
    spec.fibers.push_back(
        straight_fiber(f, Vec3(0, y0, 0) - half, Vec3(0, y0, 0) + half, 1, Vec3(0, -v, 0)));
    spec.run.duration = 2.5 * t_c;
    spec.run.output_interval = spec.run.duration;
    set_method(spec, job.method, delta, v, f.radius);
    BuiltModel model = build_model(spec);
    const SimulationResult r = simulate(spec, model);
    const RunKey key{name, trimmed(angle), job.E_b, job.method, 1};
    const double e = (r.final_state.v[1] - r.final_state.v[0]).y() / v;
    const double spin = max_spin(r.final_state, 0, 2) * 0.5 * l / v;
    std::vector<Check> checks;
    checks.push_back(relative_check(key, "restitution", e, f.e, kRestitutionTolerance));
    const double bound = 2.0 * l * angle / delta + 1e-9;
    checks.push_back(make_check(key, "spin / allowed", spin, bound, spin / bound, 1.0));
    finish(runner, key, r, t_c, std::move(checks));
  });
}

/// A free fiber L = 5 mm, r = 0.5 mm of n elements, at rest, no gravity, contacts on (a floor
/// far away). Elements shorter than the diameter overlap their second neighbours at rest; they
/// must not push each other.
void short_element_fiber_at_rest(const Grid& grid, Runner& runner) {
  const std::string name = "short_element_fiber_at_rest";
  const FiberMat f;
  const double L = 5e-3, duration = 1e-3;
  runner.report().add_note(
      name,
      "A free fiber (L 5 mm, r 0.5 mm, rho 1000, contact E 1e9 Pa) of n elements at rest, no "
      "gravity, with contacts on (a floor 1 m away). Asserted: its end-to-end distance changes "
      "by less than 1e-12 of L in 1 ms and no contact energy appears. When only bonded "
      "neighbours were excluded, 10 elements stretched the fiber by 7 % within 1 ms and held "
      "0.21 J of contact energy.");
  const std::vector<Job> jobs = jobs_of(grid);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& job = jobs[i];
    CaseSpec spec = base_spec(f, job.E_b);
    spec.fibers.push_back(straight_fiber(f, Vec3(0, 0, 0), Vec3(L, 0, 0), job.elements));
    spec.planes.push_back(floor_plane(-1.0));
    spec.run.duration = duration;
    spec.run.output_interval = duration / 10.0;
    spec.integrator.method = job.method;
    BuiltModel model = build_model(spec);
    const auto last = static_cast<std::size_t>(job.elements - 1);
    const double d0 =
        (model.system->initial_state().x[last] - model.system->initial_state().x[0]).norm();
    const SimulationResult r = simulate(spec, model);
    const RunKey key{name, "fiber at rest", job.E_b, job.method, job.elements};
    const double stretch = ((r.final_state.x[last] - r.final_state.x[0]).norm() - d0) / L;
    double contact = 0.0;
    if (!r.failed)
      for (double c : r.series("energy.contact")) contact = std::max(contact, std::abs(c));
    std::vector<Check> checks;
    checks.push_back(make_check(key, "|end-to-end change| / L", stretch, 0.0, stretch, 1e-12));
    checks.push_back(make_check(key, "max contact energy [J]", contact, 0.0, contact, 1e-30));
    finish(runner, key, r, 1e-3, std::move(checks));
  });
}

}  // namespace

std::vector<Benchmark> fiber_contact_benchmarks() {
  auto grid = [](std::vector<std::string> methods, std::vector<double> moduli,
                 std::vector<int> elements, std::vector<double> params = {0.0}) {
    return Grid{std::move(moduli), std::move(methods), std::move(elements), std::move(params)};
  };
  const std::vector<double> decades{1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10};
  std::vector<Benchmark> b;
  b.push_back({"fiber_flat_drop", fiber_flat_drop, grid(kAllMethods, decades, {4, 10, 20}),
               grid({"explicit", "cvode"}, {1e2, 1e10}, {10})});
  b.push_back({"fiber_resting_on_plane", fiber_resting_on_plane, grid(kAllMethods, {1e10}, {10}),
               grid({"explicit", "cvode"}, {1e10}, {10})});
  b.push_back({"parallel_elements", parallel_elements,
               grid(kAllMethods, {1e9}, {1}, {0.0, 1e-9, 1e-6, 1e-3}),
               grid({"explicit", "cvode"}, {1e9}, {1}, {0.0, 1e-9, 1e-3})});
  b.push_back({"short_element_fiber_at_rest", short_element_fiber_at_rest,
               grid(kAllMethods, {1e6, 1e10}, {4, 10}), grid({"explicit", "cvode"}, {1e6}, {10})});
  return b;
}

}  // namespace fiberdem::verification
