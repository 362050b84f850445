#include "verification/contact_suite.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace fiberdem::verification::contact_suite {

namespace {

/// Samples per reference contact time in the sampled runs. The explicit step limit of a contact
/// is contact_fraction (0.02) times the Hertz time at its normal speed, so sampling at t_c/50
/// makes the explicit steps no finer than the default at the approach speed (a little finer
/// near maximum compression, where the normal speed is small).
constexpr int kSamplesPerContact = 50;

/// Normal force on the model's first plane, N.
double plane_force(const BuiltModel& model, const State& s, double t) {
  return model.contacts->target_normal_forces(t, s)[model.plane_targets.front().second];
}

/// The fixed plane z = 0 ("floor"), normal +z.
PlaneSpec floor_plane(const std::string& material) {
  PlaneSpec p;
  p.name = "floor";
  p.point = {0.0, 0.0, 0.0};
  p.normal = {0.0, 0.0, 1.0};
  p.material = material;
  return p;
}

}  // namespace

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

double capsule_mass(const Mat& m, double r, double l) {
  return m.density * (kPi * r * r * l + 4.0 / 3.0 * kPi * r * r * r);
}

void set_method(CaseSpec& spec, const std::string& method, const Hertz& ref) {
  spec.integrator.method = method;
  if (method == "explicit") return;
  spec.integrator.rtol = kImplicitRtol;
  spec.integrator.atol.position = kImplicitAtolPosition * ref.delta_max();
  spec.integrator.atol.velocity = kImplicitAtolVelocity * ref.v;
  spec.integrator.atol.orientation = kImplicitAtolPosition * ref.delta_max() / ref.R_star;
  spec.integrator.atol.angular_velocity = kImplicitAtolVelocity * ref.v / ref.R_star;
}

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

double normal_velocity(const Scenario& sc, const State& s) {
  Vec3 v = s.v[static_cast<std::size_t>(sc.body)];
  if (sc.other >= 0) v -= s.v[static_cast<std::size_t>(sc.other)];
  return v.dot(sc.normal);
}

RunKey key_of(const std::string& benchmark, const Scenario& sc, const std::string& method, int n) {
  return {benchmark, sc.label, sc.E_moving, method, n};
}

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

CaseSpec empty_spec() {
  CaseSpec spec;
  spec.source = "fiberdem verify";
  spec.run.gravity = {0.0, 0.0, 0.0};
  return spec;
}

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
  sc.spec.planes.push_back(floor_plane(wall.name));
  sc.body = 0;
  sc.normal = Vec3::UnitZ();
  sc.probe = [R](const BuiltModel& m, const State& st, double t) {
    return std::make_pair(R - st.x[static_cast<std::size_t>(m.sphere_bodies[0])].z(),
                          plane_force(m, st, t));
  };
  return sc;
}

Scenario steel_ball_plane(double e) {
  Mat ball = kSteel;
  ball.e = e;
  Mat plane = kSteel;
  plane.name = "steel_plane";
  plane.e = 1.0;  // the pair's e is the ball's (min)
  return sphere_plane(
      e == 1.0 ? "steel ball - steel plane" : fmt::format("steel ball e={}", trimmed(e)), ball,
      plane, 0.02, 0.4);
}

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

std::pair<Vec3, Vec3> element_ends(const State& s, std::size_t body) {
  const Vec3 axis = s.q[body].normalized() * Vec3(0.0, 0.0, 0.5 * kElementLength);
  return {s.x[body] - axis, s.x[body] + axis};
}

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
  sc.spec.planes.push_back(floor_plane(plane.name));
  sc.body = 0;
  sc.normal = Vec3::UnitZ();
  sc.probe = [](const BuiltModel& m, const State& st, double t) {
    const auto [a, b] = element_ends(st, 0);
    return std::make_pair(kFiberRadius - std::min(a.z(), b.z()), plane_force(m, st, t));
  };
  return sc;
}

Scenario oblique_scenario(double angle_deg) {
  const double th = angle_deg * kPi / 180.0;
  Scenario sc = sphere_plane(fmt::format("{} deg", trimmed(angle_deg)), kAlumina, kRigid,
                             kObliqueRadius, kObliqueSpeed * std::cos(th));
  sc.spec.spheres[0].velocity = {kObliqueSpeed * std::sin(th), 0.0, -kObliqueSpeed * std::cos(th)};
  return sc;
}

}  // namespace fiberdem::verification::contact_suite
