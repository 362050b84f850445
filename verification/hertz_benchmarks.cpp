/// The Hertz impact benchmarks: undamped, frictionless impacts of spheres and sphero-cylinder
/// elements on a plane and on each other, against the closed-form Hertz answer.
#include <fmt/format.h>

#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "contact/closest_points.hpp"
#include "contact/hertz_mindlin.hpp"
#include "verification/contact_suite.hpp"

namespace fiberdem::verification::contact_suite {

namespace {

constexpr double kReboundTolerance = 0.005;  ///< |v_out| / |v_in|

/// Normal force on body b from the run's contact model, along n.
double body_force(const BuiltModel& model, const State& s, double t, int b, const Vec3& n) {
  Forces f;
  f.reset(s.size());
  model.contacts->add_forces(t, s, f);
  return f.force[static_cast<std::size_t>(b)].dot(n);
}

Scenario al_alloy_wall() {
  return sphere_plane("Al alloy - rigid wall", kAlAlloy, kRigid, 0.1, 0.2);
}

/// Two equal free spheres approaching along x at +-v/2.
Scenario sphere_sphere(const Mat& m, double R, double v) {
  Scenario sc;
  sc.label = fmt::format("{} - {}", m.name, m.name);
  sc.E_moving = m.E;
  sc.ref = {e_star(m, m), 0.5 * R, 0.5 * sphere_mass(m, R), v};
  sc.spec = empty_spec();
  sc.spec.materials[m.name] = material_spec(m);
  const double gap = kLead * sc.ref.duration() * v;
  for (int i = 0; i < 2; ++i) {
    SphereSpec s;
    s.material = m.name;
    s.radius = R;
    const double side = i == 0 ? -1.0 : 1.0;
    s.position = {side * (R + 0.5 * gap), 0.0, 0.0};
    s.velocity = {-side * 0.5 * v, 0.0, 0.0};
    sc.spec.spheres.push_back(s);
  }
  sc.body = 1;
  sc.other = 0;
  sc.normal = Vec3::UnitX();
  sc.probe = [R](const BuiltModel& mdl, const State& st, double t) {
    const auto a = static_cast<std::size_t>(mdl.sphere_bodies[0]);
    const auto b = static_cast<std::size_t>(mdl.sphere_bodies[1]);
    const Vec3 d = st.x[b] - st.x[a];
    return std::make_pair(2.0 * R - d.norm(),
                          body_force(mdl, st, t, static_cast<int>(b), d.normalized()));
  };
  return sc;
}

/// Two free elements crossing at right angles (A along x at rest, B along y above it moving -z).
Scenario crossing_elements() {
  Scenario sc;
  sc.label = "crossing elements";
  sc.E_moving = kResin.E;
  const double m = capsule_mass(kResin, kFiberRadius, kElementLength);
  sc.ref = {e_star(kResin, kResin), 0.5 * kFiberRadius, 0.5 * m, kDropSpeed};
  sc.spec = empty_spec();
  sc.spec.materials[kResin.name] = material_spec(kResin);
  const double h = 0.5 * kElementLength;
  const double z0 = 2.0 * kFiberRadius + kLead * sc.ref.duration() * kDropSpeed;
  sc.spec.fibers.push_back(
      one_element(kResin, Vec3(-h, 0.0, 0.0), Vec3(h, 0.0, 0.0), Vec3::Zero()));
  sc.spec.fibers.push_back(
      one_element(kResin, Vec3(0.0, -h, z0), Vec3(0.0, h, z0), Vec3(0.0, 0.0, -kDropSpeed)));
  sc.body = 1;
  sc.other = 0;
  sc.normal = Vec3::UnitZ();
  sc.probe = [](const BuiltModel& mdl, const State& st, double t) {
    const auto [a0, a1] = element_ends(st, 0);
    const auto [b0, b1] = element_ends(st, 1);
    const SegmentClosestPoints cp = closest_points_segments(a0, a1, b0, b1);
    const Vec3 n = (cp.point_q - cp.point_p).normalized();
    return std::make_pair(2.0 * kFiberRadius - cp.distance, body_force(mdl, st, t, 1, n));
  };
  return sc;
}

struct ContactInterval {
  double start = kNaN, end = kNaN;
  double duration() const { return end - start; }
};

/// First interval where the overlap is positive, its ends interpolated linearly.
ContactInterval contact_interval(const Trace& tr) {
  ContactInterval c;
  const auto& o = tr.overlap;
  std::size_t i = 0;
  while (i < o.size() && !(o[i] > 0.0)) ++i;
  if (i == 0 || i >= o.size()) return c;
  c.start = tr.t[i - 1] + (tr.t[i] - tr.t[i - 1]) * (0.0 - o[i - 1]) / (o[i] - o[i - 1]);
  std::size_t j = i;
  while (j < o.size() && o[j] > 0.0) ++j;
  if (j >= o.size()) return c;
  c.end = tr.t[j - 1] + (tr.t[j] - tr.t[j - 1]) * o[j - 1] / (o[j - 1] - o[j]);
  return c;
}

/// The Hertz checks of a sampled run: max overlap, peak force, contact time, rebound; plus the
/// rebound of an unsampled run (default steps, no output in between).
std::vector<Check> hertz_checks(const RunKey& key, const Scenario& sc, const ImpactRun& sampled,
                                const ImpactRun& free_run) {
  std::vector<Check> checks;
  const ContactInterval ci = contact_interval(sampled.trace);
  checks.push_back(relative_check(key, "max overlap [m]", refined_max(sampled.trace.overlap),
                                  sc.ref.delta_max(), kHertzTolerance));
  checks.push_back(relative_check(key, "peak force [N]", refined_max(sampled.trace.force),
                                  sc.ref.force_max(), kHertzTolerance));
  checks.push_back(
      relative_check(key, "contact time [s]", ci.duration(), sc.ref.duration(), kHertzTolerance));
  const double v0 = sc.ref.v;
  const double ratio = normal_velocity(sc, sampled.result.final_state) / v0;
  checks.push_back(relative_check(key, "rebound |v_out|/|v_in|", ratio, 1.0, kReboundTolerance));
  const double ratio_free = normal_velocity(sc, free_run.result.final_state) / v0;
  Check c = relative_check(key, "rebound, unsampled run", ratio_free, 1.0, kReboundTolerance);
  c.note = fmt::format("{} steps", free_run.result.stats.steps);
  checks.push_back(c);
  return checks;
}

/// Runs sampled + unsampled impacts of `scenarios[param]` for every method and checks Hertz.
void hertz_benchmark(const std::string& name, const std::vector<Scenario>& scenarios,
                     const Grid& grid, Runner& runner,
                     const std::function<void(const RunKey&, const Scenario&, const ImpactRun&,
                                              std::vector<Check>&)>& extra = {}) {
  std::vector<std::pair<std::size_t, std::string>> jobs;
  for (double p : grid.params)
    for (const std::string& m : grid.methods) jobs.emplace_back(static_cast<std::size_t>(p), m);
  std::vector<Trace> traces(jobs.size());
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Scenario& sc = scenarios.at(jobs[i].first);
    const std::string& method = jobs[i].second;
    const ImpactRun sampled = run_scenario(sc, method, true, default_duration(sc));
    const ImpactRun free_run = run_scenario(sc, method, false, default_duration(sc));
    const RunKey key = key_of(name, sc, method);
    std::vector<Check> checks = hertz_checks(key, sc, sampled, free_run);
    if (extra) extra(key, sc, sampled, checks);
    traces[i] = sampled.trace;
    finish(runner, key, sampled.result, sc.ref.duration(), std::move(checks));
  });
  // Force histories F/F_max against (t - t_touch)/t_c, one plot per case, one series per method.
  for (std::size_t c = 0; c < scenarios.size(); ++c) {
    Curve curve;
    curve.name = fmt::format("{}.case{}", name, c);
    curve.x_label = "(t - t_touch) / t_c";
    const Scenario& sc = scenarios[c];
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (jobs[i].first != c || traces[i].t.empty()) continue;
      if (curve.x.empty())
        for (double t : traces[i].t) curve.x.push_back(t / sc.ref.duration() - kLead);
      std::vector<double> y;
      for (double f : traces[i].force) y.push_back(f / sc.ref.force_max());
      y.resize(curve.x.size(), kNaN);
      curve.series.push_back(jobs[i].second);
      curve.y.push_back(std::move(y));
    }
    if (!curve.series.empty()) runner.report().add_curve(std::move(curve));
  }
}

/// The reference formulas against the worked numbers of Chung & Ooi (2011), tests 1-2.
void reference_table_checks(Runner& runner, const std::string& name, const Hertz& h,
                            const std::string& label, double E, double delta, double force,
                            double t_c) {
  const RunKey key{name, label, E, "analytic", 0};
  runner.report().add_check(
      relative_check(key, "Chung & Ooi delta_max [m]", h.delta_max(), delta, 1e-4));
  runner.report().add_check(
      relative_check(key, "Chung & Ooi F_max [N]", h.force_max(), force, 1e-4));
  runner.report().add_check(relative_check(key, "Chung & Ooi t_c [s]", h.duration(), t_c, 1e-4));
  runner.report().add_check(
      relative_check(key, "t_c closed form [s]", h.duration_closed_form(), h.duration(), 1e-6));
}

}  // namespace

void sphere_plane_hertz(const Grid& grid, Runner& runner) {
  const std::string name = "sphere_plane_hertz";
  const std::vector<Scenario> scenarios{al_alloy_wall(), steel_ball_plane()};
  runner.report().add_note(
      name,
      "Undamped (e = 1, mu = 0) sphere dropped along the normal of a fixed plane, no gravity. "
      "Cases: 0 = Al alloy sphere (E 70 GPa, nu 0.3, rho 2699, R 0.1 m, 0.2 m/s) on a rigid wall "
      "(E = 1e20 Pa: case files must be finite), Chung & Ooi test 2; 1 = the study's steel ball "
      "(E 200 GPa, nu 0.3, rho 7800, R 2 cm, 0.4 m/s) on a fixed steel plane (E* = E/(2(1-nu^2))). "
      "Reference: Hertz, delta_max = (15 m v^2/(16 E* sqrt(R)))^(2/5), F_max = (4/3) E* sqrt(R) "
      "delta_max^(3/2), t_c = 2.9432752 delta_max/v. Max overlap from the sphere position, peak "
      "force from plane.floor.force (both refined by a parabola through the largest sample), "
      "contact time between the interpolated zero crossings of the overlap, all sampled every "
      "t_c/50; asserted within 1 %. Rebound |v_out|/|v_in| within 0.5 % in that run and in an "
      "unsampled run (a single output at the end, so the integrator takes its default steps). "
      "The 'analytic' rows check the formulas against the Chung & Ooi (2011) table and the mixing "
      "rule's "
      "E* for a rigid wall (E = 1e20 and E = +inf, accepted by the law but not by case files).");
  // Analytic rows: the reference table, and E* of the rigid wall.
  reference_table_checks(runner, name, scenarios[0].ref, scenarios[0].label, kAlAlloy.E, 49.717e-6,
                         11369.9, 731.66e-6);
  const double E_ref = kAlAlloy.E / (1.0 - kAlAlloy.nu * kAlAlloy.nu);
  const ContactMaterial al{kAlAlloy.E, kAlAlloy.nu, 1.0, 0.0};
  for (const double E_wall : {kRigid.E, kInf}) {
    const MaterialPair mp = mix_materials(al, {E_wall, kRigid.nu, 1.0, kRigid.mu});
    runner.report().add_check(
        relative_check({name, fmt::format("wall E={}", trimmed(E_wall)), kAlAlloy.E, "analytic", 0},
                       "E* = E/(1-nu^2)", mp.E_star, E_ref, 1e-9));
  }
  hertz_benchmark(name, scenarios, grid, runner);
}

void sphere_sphere_hertz(const Grid& grid, Runner& runner) {
  const std::string name = "sphere_sphere_hertz";
  const std::vector<Scenario> scenarios{sphere_sphere(kGlass, 0.01, 20.0)};
  runner.report().add_note(
      name,
      "Two free glass spheres (E 48 GPa, nu 0.2, rho 2800, R 1 cm; Chung & Ooi test 1) approach "
      "at +-10 m/s, undamped, no friction: E* = E/(2(1-nu^2)), R* = R/2, m* = m/2, v = 20 m/s. "
      "Peak force is the normal force on sphere 1 from the run's ContactModel::add_forces; "
      "otherwise as sphere_plane_hertz (1 %, rebound of the relative velocity 0.5 %). Also "
      "checked: the total momentum stays zero (|m v0 + m v1| / (m v) <= 1e-9).");
  reference_table_checks(runner, name, scenarios[0].ref, scenarios[0].label, kGlass.E, 274.11e-6,
                         10696.9, 40.339e-6);
  hertz_benchmark(
      name, scenarios, grid, runner,
      [](const RunKey& key, const Scenario& sc, const ImpactRun& run, std::vector<Check>& checks) {
        const State& s = run.result.final_state;
        const double p = (s.v[0] + s.v[1]).norm() / sc.ref.v;
        checks.push_back(make_check(key, "momentum |p| / (m v)", p, 0.0, p, 1e-9));
      });
}

void spherocylinder_drop(const Grid& grid, Runner& runner) {
  const std::string name = "spherocylinder_drop";
  const std::vector<Scenario> scenarios{element_drop(false), element_drop(true),
                                        crossing_elements()};
  runner.report().add_note(
      name,
      "One-element fibers of the study's resin (r 1 mm, cylinder length 10 mm, rho 1200, "
      "E 2.5 GPa, nu 0.3; e = 1, mu = 0), no gravity, 0.4 m/s. Cases: 0 = dropped flat (axis "
      "horizontal) on a fixed steel plane; 1 = dropped end-on (axis vertical); 2 = two free "
      "elements crossing at right angles, one moving toward the other. 'The Hertz answer for the "
      "equivalent radius' is the point-contact Hertz impact with the R* that contact_geometry.hpp "
      "documents for the pair: element-plane R* = r (case 0: both axis ends equally deep, the "
      "contact sits at the axis midpoint; case 1: the hemispherical cap of the deeper end), and "
      "element-element R* = r/2; E* from both materials; m* = the element's mass (cylinder plus "
      "the two half-sphere caps, rho pi r^2 l + (4/3) pi r^3 rho), m/2 for the two free elements. "
      "Case 0 is therefore the model's point-contact idealisation: a real cylinder lying flat "
      "makes a line contact (force about linear in the overlap, much stiffer); the check "
      "verifies the implementation, not that idealisation. Checks as sphere_plane_hertz (1 %, "
      "rebound 0.5 %), plus the element mass in the built model and, for the symmetric cases, "
      "that no spin arises (|omega| r / v <= 1e-9).");
  hertz_benchmark(
      name, scenarios, grid, runner,
      [](const RunKey& key, const Scenario& sc, const ImpactRun& run, std::vector<Check>& checks) {
        const double m = sc.other >= 0 ? 2.0 * sc.ref.m_star : sc.ref.m_star;
        checks.push_back(relative_check(key, "element mass [kg]", run.mass_check, m, 1e-12));
        double spin = 0.0;
        for (const Vec3& w : run.result.final_state.w)
          spin = std::max(spin, w.norm() * kFiberRadius / sc.ref.v);
        checks.push_back(make_check(key, "spin |omega| r / v", spin, 0.0, spin, 1e-9));
      });
}

}  // namespace fiberdem::verification::contact_suite
