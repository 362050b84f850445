#include "verification/contact_benchmarks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "contact/closest_points.hpp"
#include "contact/hertz_mindlin.hpp"

namespace fiberdem::verification {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Samples per reference contact time in the sampled runs. The explicit step limit of a contact
/// is contact_fraction (0.02) times the Hertz time at its normal speed, so sampling at t_c/50
/// makes the explicit steps no finer than the default at the approach speed (a little finer
/// near maximum compression, where the normal speed is small).
constexpr int kSamplesPerContact = 50;
constexpr double kLead = 0.1;  ///< first touch after this many t_c
constexpr double kTail = 0.3;  ///< runs end this many t_c after the reference contact end

constexpr double kHertzTolerance = 0.01;     ///< peak force, max overlap, contact time
constexpr double kReboundTolerance = 0.005;  ///< |v_out| / |v_in|
constexpr double kRestitutionTolerance = 0.01;
constexpr double kImpulseTolerance = 0.01;  ///< gross-sliding rebound velocity and spin
constexpr double kEnergyTolerance = 1e-4;
constexpr double kAgreeTolerance = 0.005;

/// Implicit methods: relative tolerance, and absolute ones scaled to the impact. The defaults
/// (rtol 1e-4; atol from the fiber length scale, 1e-6 m and 1e-6 m/s without fibers) leave the
/// step at the contact cap, where BDF orders 1-2 damp: the elastic chain then loses 0.5 % of its
/// energy with CVODE and IDA. The velocity tolerance is the one that matters (measured: 1e-5 v
/// loses 3e-3, 1e-6 v 3e-4, 1e-7 v 7e-5 of the 8-sphere chain's energy, 1e-4 with 10).
constexpr double kImplicitRtol = 1e-6;
constexpr double kImplicitAtolPosition = 1e-4;  ///< of delta_max
constexpr double kImplicitAtolVelocity = 2e-8;  ///< of the impact speed

const std::vector<std::string> kAllMethods{"explicit", "cvode", "ida", "arkode", "imex"};

// ---------------------------------------------------------------------------------------------
// Materials and the Hertz reference (closed forms, independent of the contact code)
// ---------------------------------------------------------------------------------------------

struct Mat {
  std::string name;
  double density = 0.0, E = 0.0, nu = 0.3, e = 1.0, mu = 0.0;
};

/// A rigid wall: E = 1e20 Pa (case files must be finite; E* then differs from E/(1 - nu^2) of
/// the partner by 1e-9), e = 1 and a large mu, so that the mixing rule (e = min, mu = min) leaves
/// the partner's values.
const Mat kRigid{"rigid", 1.0, 1e20, 0.3, 1.0, 1e3};
/// Chung & Ooi 2011 test 2: aluminium alloy sphere.
const Mat kAlAlloy{"al_alloy", 2699.0, 70e9, 0.3, 1.0, 0.0};
/// The study's ball and plate steel (as cases/impact_demo.toml).
const Mat kSteel{"steel", 7800.0, 2e11, 0.3, 1.0, 0.0};
/// Chung & Ooi 2011 test 1: glass.
const Mat kGlass{"glass", 2800.0, 48e9, 0.2, 1.0, 0.0};
/// Chung & Ooi 2011 test 4: aluminium oxide, e = 0.98, mu = 0.092.
const Mat kAlumina{"alumina", 4000.0, 380e9, 0.23, 0.98, 0.092};
/// The study's resin fibers (as cases/impact_demo.toml).
const Mat kResin{"resin", 1200.0, 2.5e9, 0.3, 1.0, 0.0};

MaterialSpec material_spec(const Mat& m) {
  MaterialSpec s;
  s.name = m.name;
  s.density = m.density;
  s.youngs_modulus = m.E;
  s.poisson_ratio = m.nu;
  s.restitution = m.e;
  s.friction = m.mu;
  return s;
}

double e_star(const Mat& a, const Mat& b) {
  return 1.0 / ((1.0 - a.nu * a.nu) / a.E + (1.0 - b.nu * b.nu) / b.E);
}

double sphere_mass(const Mat& m, double R) {
  return m.density * 4.0 / 3.0 * kPi * R * R * R;
}

/// A capsule: cylinder of length l plus two half spheres (the fiber builder's one-element mass).
double capsule_mass(const Mat& m, double r, double l) {
  return m.density * (kPi * r * r * l + 4.0 / 3.0 * kPi * r * r * r);
}

/// Undamped Hertz impact at normal relative speed v (Johnson 1985, ch. 11).
struct Hertz {
  double E_star = 0.0, R_star = 0.0, m_star = 0.0, v = 0.0;
  double k() const { return 4.0 / 3.0 * E_star * std::sqrt(R_star); }
  double delta_max() const {
    return std::pow(15.0 * m_star * v * v / (16.0 * E_star * std::sqrt(R_star)), 0.4);
  }
  double force_max() const { return k() * std::pow(delta_max(), 1.5); }
  double duration() const { return 2.9432752 * delta_max() / v; }
  /// The closed form 2.8682657 (m*^2 / (R* E*^2 v))^(1/5) (must equal duration()).
  double duration_closed_form() const {
    return 2.8682657 * std::pow(m_star * m_star / (R_star * E_star * E_star * v), 0.2);
  }
};

std::string trimmed(double v) {
  return fmt::format("{:g}", v);
}

// ---------------------------------------------------------------------------------------------
// Running one impact
// ---------------------------------------------------------------------------------------------

/// Overlap (m) and normal contact force (N, > 0 pressing) of the pair under test at a state.
using Probe = std::function<std::pair<double, double>(const BuiltModel&, const State&, double)>;

/// One impact case: the spec (method and sampling are set per run), its reference, how to
/// probe it, and what to measure the rebound on.
struct Scenario {
  std::string label;
  CaseSpec spec;
  Hertz ref;
  double E_moving = 0.0;  ///< shown as the report's E_b
  Probe probe;
  int body = 0;                 ///< the moving body
  int other = -1;               ///< its partner body (-1: a fixed wall)
  Vec3 normal = Vec3::UnitZ();  ///< from the partner to the moving body
};

struct Trace {
  std::vector<double> t, overlap, force;
};

struct ImpactRun {
  SimulationResult result;
  Trace trace;
  double mass_check = kNaN;  ///< mass of the moving body in the built model, kg
};

/// explicit and imex step at the contact limit, without error control: their accuracy is set
/// by integrator.contact_fraction, not by tolerances.
bool fixed_contact_steps(const std::string& method) {
  return method == "explicit" || method == "imex";
}

/// Sets the method and, for the implicit ones, tolerances scaled to the impact.
void set_method(CaseSpec& spec, const std::string& method, const Hertz& ref) {
  spec.integrator.method = method;
  if (method == "explicit") return;
  spec.integrator.rtol = kImplicitRtol;
  spec.integrator.atol.position = kImplicitAtolPosition * ref.delta_max();
  spec.integrator.atol.velocity = kImplicitAtolVelocity * ref.v;
  spec.integrator.atol.orientation = kImplicitAtolPosition * ref.delta_max() / ref.R_star;
  spec.integrator.atol.angular_velocity = kImplicitAtolVelocity * ref.v / ref.R_star;
}

/// sampled: output every t_c/50 with the probe; otherwise a single output at the end (the
/// integrator then takes its default steps, undisturbed by output times).
ImpactRun run_scenario(const Scenario& sc, const std::string& method, bool sampled,
                       double duration) {
  CaseSpec spec = sc.spec;
  set_method(spec, method, sc.ref);
  spec.run.duration = duration;
  spec.run.output_interval = sampled ? sc.ref.duration() / kSamplesPerContact : duration;
  BuiltModel model = build_model(spec);
  ImpactRun out;
  out.mass_check = model.system->inertia()[static_cast<std::size_t>(sc.body)].mass;
  RunOptions options;
  if (sampled)
    options.on_output = [&](const State& s, double t, int) {
      const auto [overlap, force] = sc.probe(model, s, t);
      out.trace.t.push_back(t);
      out.trace.overlap.push_back(overlap);
      out.trace.force.push_back(force);
    };
  out.result = simulate(spec, model, options);
  return out;
}

double default_duration(const Scenario& sc) {
  return (kLead + 1.0 + kTail) * sc.ref.duration();
}

/// Normal force on body b from the run's contact model, along n.
double body_force(const BuiltModel& model, const State& s, double t, int b, const Vec3& n) {
  Forces f;
  f.reset(s.size());
  model.contacts->add_forces(t, s, f);
  return f.force[static_cast<std::size_t>(b)].dot(n);
}

double plane_force(const BuiltModel& model, const State& s, double t) {
  return model.contacts->target_normal_forces(t, s)[model.plane_targets.front().second];
}

/// Maximum of y over the samples, refined by a parabola through its neighbours.
double refined_max(const std::vector<double>& y) {
  if (y.empty()) return kNaN;
  const std::size_t k = static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin());
  if (k == 0 || k + 1 >= y.size()) return y[k];
  const double a = y[k - 1], b = y[k], c = y[k + 1];
  const double den = a - 2.0 * b + c;
  if (!(den < 0.0)) return b;
  const double d = 0.5 * (a - c) / den;
  return b - 0.25 * (a - c) * d;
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

/// Normal relative velocity of the moving body (minus its partner's) along the normal.
double normal_velocity(const Scenario& sc, const State& s) {
  Vec3 v = s.v[static_cast<std::size_t>(sc.body)];
  if (sc.other >= 0) v -= s.v[static_cast<std::size_t>(sc.other)];
  return v.dot(sc.normal);
}

RunKey key_of(const std::string& benchmark, const Scenario& sc, const std::string& method,
              int n = 1) {
  return {benchmark, sc.label, sc.E_moving, method, n};
}

/// Records the run (and a failed check if it failed) and prints one progress line.
void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double t_c,
            std::vector<Check> checks) {
  const bool ok = record_run(runner, key, r, t_c, checks);
  std::string worst = "done";
  double worst_ratio = -1.0;
  for (const Check& c : checks) {
    if (c.criterion != Criterion::error_at_most || !(c.tolerance > 0.0)) continue;
    const double ratio = std::isfinite(c.error) ? std::abs(c.error) / c.tolerance : kInf;
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = fmt::format("{} error {:.3e}", c.quantity, c.error);
    }
  }
  runner.progress(fmt::format("verify: {} {} {}: {} {} ({:.2f} s, {} steps)", key.benchmark,
                              key.label, key.method, worst, ok ? "pass" : "FAIL", r.wall_time,
                              r.stats.steps));
  for (Check& c : checks) runner.report().add_check(std::move(c));
}

Check relative_check(const RunKey& key, const std::string& quantity, double value, double reference,
                     double tolerance) {
  return make_check(key, quantity, value, reference, (value - reference) / reference, tolerance);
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

// ---------------------------------------------------------------------------------------------
// Scenarios
// ---------------------------------------------------------------------------------------------

CaseSpec empty_spec() {
  CaseSpec spec;
  spec.source = "fiberdem verify";
  spec.run.gravity = {0.0, 0.0, 0.0};
  return spec;
}

/// A sphere falling along -z onto the fixed plane z = 0, first touch after kLead t_c.
Scenario sphere_plane(const std::string& label, const Mat& ball, const Mat& wall, double R,
                      double v) {
  Scenario sc;
  sc.label = label;
  sc.E_moving = ball.E;
  sc.ref = {e_star(ball, wall), R, sphere_mass(ball, R), v};
  sc.spec = empty_spec();
  sc.spec.materials[ball.name] = material_spec(ball);
  sc.spec.materials[wall.name] = material_spec(wall);
  SphereSpec s;
  s.material = ball.name;
  s.radius = R;
  s.position = {0.0, 0.0, R + kLead * sc.ref.duration() * v};
  s.velocity = {0.0, 0.0, -v};
  sc.spec.spheres.push_back(s);
  PlaneSpec p;
  p.name = "floor";
  p.point = {0.0, 0.0, 0.0};
  p.normal = {0.0, 0.0, 1.0};
  p.material = wall.name;
  sc.spec.planes.push_back(p);
  sc.body = 0;
  sc.normal = Vec3::UnitZ();
  sc.probe = [R](const BuiltModel& m, const State& st, double t) {
    return std::make_pair(R - st.x[static_cast<std::size_t>(m.sphere_bodies[0])].z(),
                          plane_force(m, st, t));
  };
  return sc;
}

Scenario al_alloy_wall() {
  return sphere_plane("Al alloy - rigid wall", kAlAlloy, kRigid, 0.1, 0.2);
}

Scenario steel_ball_plane(double e = 1.0) {
  Mat ball = kSteel;
  ball.e = e;
  Mat plane = kSteel;
  plane.name = "steel_plane";
  plane.e = 1.0;  // the pair's e is the ball's (min)
  return sphere_plane(
      e == 1.0 ? "steel ball - steel plane" : fmt::format("steel ball e={}", trimmed(e)), ball,
      plane, 0.02, 0.4);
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

// Sphero-cylinder elements: the study's resin fiber, d = 2 mm, one element with a 10 mm cylinder.
constexpr double kFiberRadius = 1e-3;
constexpr double kElementLength = 1e-2;
constexpr double kDropSpeed = 0.4;

FiberSpec one_element(const Mat& m, const Vec3& start, const Vec3& end, const Vec3& v) {
  FiberSpec f;
  f.material = m.name;
  f.radius = kFiberRadius;
  f.start = {start.x(), start.y(), start.z()};
  f.end = {end.x(), end.y(), end.z()};
  f.elements = 1;
  f.velocity = {v.x(), v.y(), v.z()};
  return f;
}

/// Signed heights of the element's axis ends above z = 0, and the axis end points.
std::pair<Vec3, Vec3> element_ends(const State& s, std::size_t body) {
  const Vec3 axis = s.q[body].normalized() * Vec3(0.0, 0.0, 0.5 * kElementLength);
  return {s.x[body] - axis, s.x[body] + axis};
}

/// An element dropped flat (axis along x) or end-on (axis along z) onto a fixed steel plane.
Scenario element_drop(bool end_on) {
  Scenario sc;
  sc.label = end_on ? "element end-on" : "element flat";
  sc.E_moving = kResin.E;
  Mat plane = kSteel;
  plane.name = "steel_plane";
  sc.ref = {e_star(kResin, plane), kFiberRadius, capsule_mass(kResin, kFiberRadius, kElementLength),
            kDropSpeed};
  sc.spec = empty_spec();
  sc.spec.materials[kResin.name] = material_spec(kResin);
  sc.spec.materials[plane.name] = material_spec(plane);
  const double z0 = kFiberRadius + kLead * sc.ref.duration() * kDropSpeed;
  const Vec3 v(0.0, 0.0, -kDropSpeed);
  if (end_on)
    sc.spec.fibers.push_back(
        one_element(kResin, Vec3(0.0, 0.0, z0), Vec3(0.0, 0.0, z0 + kElementLength), v));
  else
    sc.spec.fibers.push_back(one_element(kResin, Vec3(-0.5 * kElementLength, 0.0, z0),
                                         Vec3(0.5 * kElementLength, 0.0, z0), v));
  PlaneSpec p;
  p.name = "floor";
  p.point = {0.0, 0.0, 0.0};
  p.normal = {0.0, 0.0, 1.0};
  p.material = plane.name;
  sc.spec.planes.push_back(p);
  sc.body = 0;
  sc.normal = Vec3::UnitZ();
  sc.probe = [](const BuiltModel& m, const State& st, double t) {
    const auto [a, b] = element_ends(st, 0);
    return std::make_pair(kFiberRadius - std::min(a.z(), b.z()), plane_force(m, st, t));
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

// ---------------------------------------------------------------------------------------------
// Benchmarks
// ---------------------------------------------------------------------------------------------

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

void restitution(const Grid& grid, Runner& runner) {
  const std::string name = "restitution";
  runner.report().add_note(
      name,
      "The steel ball (R 2 cm, rho 7800, E 200 GPa) on a fixed steel plane with the ball's "
      "restitution e (the plane has e = 1; mixing takes the minimum), no friction, no gravity, at "
      "impact speeds over two decades. Achieved e = |v_out/v_in| from an unsampled run (a single "
      "output at the end: default steps), asserted within 0.01 (absolute) of the input. The law "
      "clamps the total normal force at zero and calibrates the Tsuji coefficient for the clamp, "
      "so e should not depend on the speed.");
  struct Job {
    double e, v;
    std::string method;
  };
  std::vector<Job> jobs;
  for (double e : grid.params)
    for (double v : grid.moduli)
      for (const std::string& m : grid.methods) jobs.push_back({e, v, m});
  std::map<std::tuple<double, std::string>, std::vector<std::pair<double, double>>> achieved;
  std::mutex mutex;
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    Mat ball = kSteel;
    ball.e = j.e;
    Mat plane = kSteel;
    plane.name = "steel_plane";
    Scenario sc = sphere_plane(fmt::format("e={} v={} m/s", trimmed(j.e), trimmed(j.v)), ball,
                               plane, 0.02, j.v);
    const ImpactRun run = run_scenario(sc, j.method, false, default_duration(sc));
    const double e = normal_velocity(sc, run.result.final_state) / j.v;
    const RunKey key = key_of(name, sc, j.method);
    Check c = make_check(key, "achieved e", e, j.e, e - j.e, kRestitutionTolerance);
    c.note = fmt::format("{} steps", run.result.stats.steps);
    {
      std::lock_guard lock(mutex);
      achieved[{j.e, j.method}].emplace_back(j.v, e);
    }
    finish(runner, key, run.result, sc.ref.duration(), {c});
  });
  // Curve: achieved e against speed, one series per (e, method).
  Curve c;
  c.name = name;
  c.x_label = "log10(impact speed / (m/s))";
  std::vector<double> speeds = grid.moduli;
  std::sort(speeds.begin(), speeds.end());
  for (double v : speeds) c.x.push_back(std::log10(v));
  for (auto& [k, pts] : achieved) {
    c.series.push_back(fmt::format("e={} {}", trimmed(std::get<0>(k)), std::get<1>(k)));
    std::vector<double> y(c.x.size(), kNaN);
    for (const auto& [v, e] : pts)
      y[static_cast<std::size_t>(std::find(speeds.begin(), speeds.end(), v) - speeds.begin())] = e;
    c.y.push_back(y);
  }
  runner.report().add_curve(c);
}

// Chung & Ooi test 4: alumina sphere on a rigid plane, 3.9 m/s at incidence angles 5..85 deg.
constexpr double kObliqueRadius = 2.55e-3;
constexpr double kObliqueSpeed = 3.9;

Scenario oblique_scenario(double angle_deg) {
  const double th = angle_deg * kPi / 180.0;
  Scenario sc = sphere_plane(fmt::format("{} deg", trimmed(angle_deg)), kAlumina, kRigid,
                             kObliqueRadius, kObliqueSpeed * std::cos(th));
  sc.spec.spheres[0].velocity = {kObliqueSpeed * std::sin(th), 0.0, -kObliqueSpeed * std::cos(th)};
  return sc;
}

struct ObliqueOutcome {
  double vt_in, vn_in, vt_out, vn_out, w_out;
};

ObliqueOutcome oblique_outcome(const Scenario& sc, const State& s) {
  const SphereSpec& sp = sc.spec.spheres[0];
  return {sp.velocity[0], -sp.velocity[2], s.v[0].x(), s.v[0].z(), s.w[0].y()};
}

void oblique_impact(const Grid& grid, Runner& runner) {
  const std::string name = "oblique_impact";
  const double mu = kAlumina.mu, e = kAlumina.e, R = kObliqueRadius;
  const double threshold = 3.5 * mu * (1.0 + e);
  runner.report().add_note(
      name,
      fmt::format(
          "Chung & Ooi 2011 test 4: alumina sphere (E 380 GPa, nu 0.23, rho 4000, R 2.55 mm, "
          "e 0.98, mu 0.092) hits a rigid plane (E 1e20, e 1, mu 1e3: mixing keeps the sphere's) "
          "at 3.9 m/s and incidence angle theta from the normal; unsampled runs (default steps). "
          "Rigid-body impulse theory: the normal impulse is m (1+e) v_n; the contact slides "
          "throughout when tan(theta) > 7 mu (1+e)/2 = {:.4f} (theta > {:.2f} deg), and then "
          "v_t' = v_t - mu (1+e) v_n and omega' = 5 mu (1+e) v_n/(2R), asserted within 1 % "
          "(also e_n = v_n'/v_n within 0.01 at every angle). Below it, rigid-body theory has the "
          "contact-point slip v_c = v_t - omega R stop during the contact (rolling), so the "
          "friction impulse J_t stays under mu J_n. "
          "At theta <= 25 deg (safely below the rigid threshold and the elastic one of Maw, "
          "Barber & Fawcett, Psi_1 = 4 chi - 1 at {:.1f} deg) we assert: J_t/(mu J_n) <= 0.99 "
          "(so v_t' is above and omega' below the gross-sliding prediction), v_t' <= v_t, "
          "omega' > 0 (rolling sense), and |v_c'| < |v_c| (the slip ends, reverses or is "
          "reduced) with v_c'/v_c reported: negative (reversed, the tangential-compliance effect "
          "of Maw et al.) at 10-25 deg, positive at 5 deg, where the sign is set by the phase of "
          "the tangential spring oscillation at separation (Maw et al.: it depends on the ratio of "
          "its period to the contact time); this small-angle spin is sensitive to the step (at 5 "
          "deg explicit converges slowly: omega' = 18.9, 16.8, 15.1, 13.9, 13.1 rad/s at "
          "contact_fraction 0.02 ... 0.00125, CVODE at rtol 1e-8 12.6), so only the qualitative "
          "properties are asserted. 25-32 deg is the transition and is reported only. In gross "
          "sliding omega' sits about 0.1 % below impulse theory because the friction acts at the "
          "contact point, R - delta/2 from the centre. The curve shows v_c'/v_c and "
          "J_t/(mu J_n) against the angle.",
          threshold, std::atan(threshold) * 180.0 / kPi,
          std::atan((4.0 * 3.5 * (1.0 - kAlumina.nu) / (2.0 - kAlumina.nu) - 1.0) * mu *
                    (2.0 - kAlumina.nu) / (2.0 * (1.0 - kAlumina.nu))) *
              180.0 / kPi));
  std::vector<std::pair<double, std::string>> jobs;
  for (double a : grid.params)
    for (const std::string& m : grid.methods) jobs.emplace_back(a, m);
  std::vector<double> slip_ratio(jobs.size(), kNaN), impulse_ratio(jobs.size(), kNaN);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const double angle = jobs[i].first;
    const std::string& method = jobs[i].second;
    const Scenario sc = oblique_scenario(angle);
    const ImpactRun run = run_scenario(sc, method, false, default_duration(sc));
    const ObliqueOutcome o = oblique_outcome(sc, run.result.final_state);
    const RunKey key = key_of(name, sc, method);
    std::vector<Check> checks;
    const double e_n = o.vn_out / o.vn_in;
    checks.push_back(make_check(key, "e_n = v_n'/v_n", e_n, e, e_n - e, kRestitutionTolerance));
    const double vt_slide = o.vt_in - mu * (1.0 + e) * o.vn_in;
    const double w_slide = 2.5 * mu * (1.0 + e) * o.vn_in / R;
    const double jt = (o.vt_in - o.vt_out) / (mu * (o.vn_in + o.vn_out));  // J_t / (mu J_n)
    const double vc_in = o.vt_in, vc_out = o.vt_out - o.w_out * R;
    slip_ratio[i] = vc_out / vc_in;
    impulse_ratio[i] = jt;
    const double tan_theta = o.vt_in / o.vn_in;
    if (tan_theta > threshold) {
      checks.push_back(
          relative_check(key, "v_t' (gross sliding) [m/s]", o.vt_out, vt_slide, kImpulseTolerance));
      checks.push_back(relative_check(key, "omega' (gross sliding) [rad/s]", o.w_out, w_slide,
                                      kImpulseTolerance));
      checks.push_back(
          make_check(key, "J_t/(mu J_n)", jt, 1.0, jt - 1.0, 0.0, Criterion::report_only));
    } else if (angle <= 25.0) {
      Check c = make_check(key, "J_t/(mu J_n) <= 0.99 (not sliding throughout)", jt, 0.99, jt, 0.99,
                           Criterion::error_at_most);
      c.passed = std::isfinite(jt) && jt <= 0.99 && jt > 0.0;
      c.note = "asserted: 0 < J_t/(mu J_n) <= 0.99";
      checks.push_back(c);
      Check vt = make_check(key, "v_t' in (prediction, v_t] [m/s]", o.vt_out, vt_slide,
                            (o.vt_out - vt_slide) / o.vt_in, 0.0, Criterion::report_only);
      vt.criterion = Criterion::error_at_most;
      vt.tolerance = 1.0;
      vt.passed = o.vt_out > vt_slide && o.vt_out <= o.vt_in;
      vt.note = "asserted: prediction < v_t' <= v_t (error = (v_t' - prediction)/v_t)";
      checks.push_back(vt);
      Check w = make_check(key, "omega' in (0, prediction) [rad/s]", o.w_out, w_slide,
                           (o.w_out - w_slide) / w_slide, 1.0);
      w.passed = o.w_out > 0.0 && o.w_out < w_slide;
      w.note = "asserted: 0 < omega' < prediction";
      checks.push_back(w);
      Check slip =
          make_check(key, "slip v_c'/v_c (|.| < 1)", slip_ratio[i], 0.0, slip_ratio[i], 1.0);
      slip.passed = std::isfinite(slip_ratio[i]) && std::abs(slip_ratio[i]) < 1.0;
      slip.note = std::string("asserted |v_c'/v_c| < 1; ") +
                  (slip_ratio[i] < 0.0 ? "reversed" : "same direction, reduced");
      checks.push_back(slip);
    } else {
      checks.push_back(make_check(key, "J_t/(mu J_n) (transition)", jt, 1.0, jt - 1.0, 0.0,
                                  Criterion::report_only));
      checks.push_back(make_check(key, "slip v_c'/v_c (transition)", slip_ratio[i], 0.0,
                                  slip_ratio[i], 0.0, Criterion::report_only));
    }
    finish(runner, key, run.result, sc.ref.duration(), std::move(checks));
  });
  // Curves per method against the angle.
  Curve c;
  c.name = name;
  c.x_label = "incidence angle [deg]";
  c.x = grid.params;
  for (const std::string& m : grid.methods) {
    std::vector<double> slip(c.x.size(), kNaN), imp(c.x.size(), kNaN);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (jobs[i].second != m) continue;
      const auto k =
          static_cast<std::size_t>(std::find(c.x.begin(), c.x.end(), jobs[i].first) - c.x.begin());
      slip[k] = slip_ratio[i];
      imp[k] = impulse_ratio[i];
    }
    c.series.push_back("v_c'/v_c " + m);
    c.y.push_back(slip);
    c.series.push_back("J_t/(mu J_n) " + m);
    c.y.push_back(imp);
  }
  runner.report().add_curve(c);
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

void sphere_chain_energy(const Grid& grid, Runner& runner) {
  const std::string name = "sphere_chain_energy";
  const double R = 0.01, v = 0.5;
  constexpr double kFineContactFraction = 0.01;
  runner.report().add_note(
      name,
      fmt::format(
          "A row of n touching steel spheres (R 1 cm, centres 2R apart, E 200 GPa, rho 7800, "
          "e = 1, mu = 0, no gravity) is hit along its axis by an equal striker at 0.5 m/s "
          "(Newton's cradle with Hertz contacts). Total energy E = energy.kinetic + "
          "energy.contact (elastic), sampled every t_c/20 of a pair at 0.5 m/s, until every "
          "contact has opened (checked at the end). Asserted: the energy after the event and its "
          "largest excursion during the event, both within 1e-4 of E0; momentum conservation. "
          "Settings: the implicit methods at rtol {:g} and atol {:g} delta_max (positions), "
          "{:g} v (velocities). Explicit at its default settings conserves the energy after the "
          "event but its excursion during the contacts is velocity Verlet's O((omega h)^2) "
          "fluctuation, 1.9e-4 at the default contact_fraction 0.02 (reported only), so the "
          "excursion is asserted on a second explicit (and imex) run with "
          "integrator.contact_fraction = {:g} "
          "(label '... cf={:g}'; 5.6e-5 measured).",
          kImplicitRtol, kImplicitAtolPosition, kImplicitAtolVelocity, kFineContactFraction,
          kFineContactFraction));
  struct Job {
    int n;
    std::string method;
    bool fine;  ///< explicit or imex with contact_fraction kFineContactFraction
  };
  std::vector<Job> jobs;
  for (int n : grid.elements)
    for (const std::string& m : grid.methods) {
      jobs.push_back({n, m, false});
      if (fixed_contact_steps(m)) jobs.push_back({n, m, true});
    }
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    Scenario sc;
    sc.label = fmt::format("{} spheres{}", j.n,
                           j.fine ? fmt::format(" cf={:g}", kFineContactFraction) : "");
    sc.E_moving = kSteel.E;
    sc.ref = {e_star(kSteel, kSteel), 0.5 * R, 0.5 * sphere_mass(kSteel, R), v};
    sc.spec = empty_spec();
    sc.spec.materials[kSteel.name] = material_spec(kSteel);
    SphereSpec striker;
    striker.material = kSteel.name;
    striker.radius = R;
    striker.position = {-2.0 * R - kLead * sc.ref.duration() * v, 0.0, 0.0};
    striker.velocity = {v, 0.0, 0.0};
    sc.spec.spheres.push_back(striker);
    for (int k = 0; k < j.n; ++k) {
      SphereSpec s = striker;
      s.position = {2.0 * R * k, 0.0, 0.0};
      s.velocity = {0.0, 0.0, 0.0};
      sc.spec.spheres.push_back(s);
    }
    CaseSpec spec = sc.spec;
    set_method(spec, j.method, sc.ref);
    if (j.fine) spec.integrator.contact_fraction = kFineContactFraction;
    spec.run.duration = (kLead + 2.0 + 1.2 * j.n) * sc.ref.duration();
    spec.run.output_interval = sc.ref.duration() / 20.0;
    BuiltModel model = build_model(spec);
    const SimulationResult r = simulate(spec, model);
    const std::vector<double> kin = r.series("energy.kinetic");
    const std::vector<double> con = r.series("energy.contact");
    const double e0 = kin.front() + con.front();
    double worst = 0.0;
    for (std::size_t k = 0; k < kin.size(); ++k)
      worst = std::max(worst, std::abs(kin[k] + con[k] - e0) / e0);
    const double after = (kin.back() + con.back() - e0) / e0;
    const RunKey key = key_of(name, sc, j.method, j.n);
    std::vector<Check> checks;
    const bool default_explicit = fixed_contact_steps(j.method) && !j.fine;
    if (!j.fine)
      checks.push_back(make_check(key, "energy after the event (E_end - E0)/E0", after, 0.0, after,
                                  kEnergyTolerance));
    checks.push_back(
        make_check(key, "max |E(t) - E0| / E0", worst, 0.0, worst, kEnergyTolerance,
                   default_explicit ? Criterion::report_only : Criterion::error_at_most));
    const double open = con.back() / e0;
    checks.push_back(make_check(key, "contact energy at the end / E0", open, 0.0, open, 1e-12));
    Vec3 p = Vec3::Zero();
    for (const Vec3& vel : r.final_state.v) p += vel;
    const double dp = (p - Vec3(v, 0.0, 0.0)).norm() / v;
    checks.push_back(make_check(key, "momentum change / (m v)", dp, 0.0, dp, 1e-9));
    const std::size_t last = r.final_state.v.size() - 1;
    checks.push_back(make_check(key, "last sphere speed / v", r.final_state.v[last].x() / v, 1.0,
                                r.final_state.v[last].x() / v - 1.0, 0.0, Criterion::report_only));
    finish(runner, key, r, sc.ref.duration(), std::move(checks));
  });
}

/// Damped Hertz impact (Tsuji form, total force clamped at zero) solved accurately in the
/// nondimensional form of tsuji_restitution.hpp: x'' = -(x^(3/2) + alpha x^(1/4) x'), x(0) = 0,
/// x'(0) = 1, by RK4 with 2e-5 steps (steps shrink near x = 0). Returns the peak of the clamped
/// force and the restitution; force scale k d0^(3/2), d0 = (m* v^2 / k)^(2/5).
struct TsujiReference {
  double peak_force = kNaN;  ///< nondimensional
  double restitution = kNaN;
};

TsujiReference tsuji_reference(double alpha) {
  auto force = [alpha](double x, double v) {
    const double xx = std::max(x, 0.0);
    return xx * std::sqrt(xx) + alpha * std::sqrt(std::sqrt(xx)) * v;
  };
  // series start past the x^(1/4) singularity (as tsuji_restitution.cpp)
  const double tau0 = 1e-6, c2 = 1.0 - 8.0 * alpha * alpha / 9.0;
  double x =
      tau0 - 16.0 / 45.0 * alpha * std::pow(tau0, 2.25) - 4.0 / 35.0 * c2 * std::pow(tau0, 3.5);
  double v = 1.0 - 0.8 * alpha * std::pow(tau0, 1.25) - 0.4 * c2 * std::pow(tau0, 2.5);
  TsujiReference r;
  r.peak_force = 0.0;
  for (long step = 0; step < 10'000'000; ++step) {
    const double h = std::min(2e-5, 0.02 * x / std::max(std::abs(v), 1e-300));
    auto acc = [&](double xx, double vv) { return -force(xx, vv); };
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    const double f = force(x, v);
    r.peak_force = std::max(r.peak_force, f);
    if ((v < 0.0 && f <= 0.0) || x <= 0.0) {
      r.restitution = -v;
      return r;
    }
  }
  return r;
}

void methods_agree(const Grid& grid, Runner& runner) {
  const std::string name = "methods_agree";
  const double e_damped = 0.5;
  const MaterialPair steel_pair =
      mix_materials({kSteel.E, kSteel.nu, e_damped, 0.0}, {kSteel.E, kSteel.nu, 1.0, 0.0});
  const TsujiReference tsuji = tsuji_reference(steel_pair.damping_alpha);
  runner.report().add_note(
      name,
      fmt::format(
          "The same impact with every method, from runs sampled every t_c/50 (implicit: rtol {:g}, "
          "atol {:g} delta_max and {:g} v). Cases: 1 = the end-on element drop of "
          "spherocylinder_drop (undamped), 2 = the 45 deg oblique alumina impact of "
          "oblique_impact (gross sliding, e = 0.98): each implicit method's peak force and normal "
          "rebound velocity (case 2 also the rebound tangential velocity and spin) within 0.5 % "
          "of explicit. Case 0 = the steel ball on the steel plane with e = 0.5 (Tsuji damping "
          "and the no-attraction clamp): explicit itself is not within 0.5 % there (the damping "
          "term alpha sqrt(m* k) d^(1/4) v switches on with an infinite slope, so the fixed-step "
          "error converges at order ~1.2: peak force +0.67 %, +0.29 %, +0.12 % at contact_fraction "
          "0.02, 0.01, 0.005), so every method is compared with the converged damped-Hertz answer "
          "instead (the nondimensional Tsuji ODE by fine RK4 with the law's alpha = {:.6f}: peak "
          "force {:.6f} k d0^(3/2), e = {:.6f}), within 1 % (the Hertz tolerance); the "
          "difference from explicit is reported.",
          kImplicitRtol, kImplicitAtolPosition, kImplicitAtolVelocity, steel_pair.damping_alpha,
          tsuji.peak_force, tsuji.restitution));
  auto scenario = [](int c) {
    switch (c) {
      case 0:
        return steel_ball_plane(0.5);
      case 1:
        return element_drop(true);
      default:
        return oblique_scenario(45.0);
    }
  };
  std::vector<std::pair<int, std::string>> jobs;
  for (double p : grid.params)
    for (const std::string& m : grid.methods) jobs.emplace_back(static_cast<int>(p), m);
  struct Outcome {
    double force = kNaN, vn = kNaN, vt = kNaN, w = kNaN;
  };
  std::vector<Outcome> outcomes(jobs.size());
  std::vector<Scenario> scenarios(jobs.size());
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Scenario sc = scenario(jobs[i].first);
    const ImpactRun run = run_scenario(sc, jobs[i].second, true, default_duration(sc));
    const State& s = run.result.final_state;
    const auto b = static_cast<std::size_t>(sc.body);
    outcomes[i] = {refined_max(run.trace.force), normal_velocity(sc, s), s.v[b].x(), s.w[b].y()};
    scenarios[i] = sc;
    std::vector<Check> checks;
    if (jobs[i].first == 0) {
      const RunKey key = key_of(name, sc, jobs[i].second);
      const double k = sc.ref.k();
      const double d0 = std::pow(sc.ref.m_star * sc.ref.v * sc.ref.v / k, 0.4);
      checks.push_back(relative_check(key, "peak force vs converged Tsuji [N]", outcomes[i].force,
                                      tsuji.peak_force * k * std::pow(d0, 1.5), kHertzTolerance));
      checks.push_back(relative_check(key, "rebound v_n vs converged Tsuji [m/s]", outcomes[i].vn,
                                      tsuji.restitution * sc.ref.v, kHertzTolerance));
    }
    finish(runner, key_of(name, sc, jobs[i].second), run.result, sc.ref.duration(),
           std::move(checks));
  });
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (jobs[i].second == "explicit") continue;
    const auto ref = std::find_if(jobs.begin(), jobs.end(), [&](const auto& j) {
      return j.first == jobs[i].first && j.second == "explicit";
    });
    const RunKey key = key_of(name, scenarios[i], jobs[i].second);
    if (ref == jobs.end()) {
      Check c = make_check(key, "explicit reference run", kNaN, kNaN, kNaN, 0.0);
      c.note = "methods_agree needs explicit in the grid";
      runner.report().add_check(c);
      continue;
    }
    const Outcome& x = outcomes[static_cast<std::size_t>(ref - jobs.begin())];
    const Outcome& y = outcomes[i];
    const Criterion crit = jobs[i].first == 0 ? Criterion::report_only : Criterion::error_at_most;
    auto vs = [&](const std::string& q, double a, double b) {
      runner.report().add_check(
          make_check(key, q + " vs explicit", a, b, (a - b) / b, kAgreeTolerance, crit));
    };
    vs("peak force [N]", y.force, x.force);
    vs("rebound v_n [m/s]", y.vn, x.vn);
    if (jobs[i].first == 2) {
      vs("rebound v_t [m/s]", y.vt, x.vt);
      vs("spin [rad/s]", y.w, x.w);
    }
  }
}

}  // namespace

std::vector<Benchmark> contact_benchmarks() {
  auto grid = [](std::vector<std::string> methods, std::vector<double> params,
                 std::vector<double> moduli = {1.0}, std::vector<int> elements = {1}) {
    return Grid{std::move(moduli), std::move(methods), std::move(elements), std::move(params)};
  };
  const std::vector<double> e_values{0.1, 0.3, 0.5, 0.7, 0.9, 1.0};
  const std::vector<double> angles{5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 60, 70, 80, 85};
  std::vector<Benchmark> b;
  b.push_back({"sphere_plane_hertz", sphere_plane_hertz, grid(kAllMethods, {0, 1}),
               grid({"explicit", "cvode"}, {1})});
  b.push_back({"sphere_sphere_hertz", sphere_sphere_hertz, grid(kAllMethods, {0}), Grid{}});
  b.push_back({"restitution", restitution, grid(kAllMethods, e_values, {0.01, 0.1, 1.0}),
               grid({"explicit"}, {0.1, 0.5, 1.0}, {0.01, 1.0})});
  b.push_back(
      {"oblique_impact", oblique_impact, grid(kAllMethods, angles), grid({"explicit"}, {10, 60})});
  b.push_back({"spherocylinder_drop", spherocylinder_drop, grid(kAllMethods, {0, 1, 2}), Grid{}});
  b.push_back({"sphere_chain_energy", sphere_chain_energy, grid(kAllMethods, {1}, {1.0}, {5, 10}),
               grid({"explicit", "arkode"}, {1}, {1.0}, {8})});
  b.push_back({"methods_agree", methods_agree, grid(kAllMethods, {0, 1, 2}), Grid{}});
  return b;
}

}  // namespace fiberdem::verification
