/// The static beam benchmarks: the clamped-free fiber under a ramped tip load, its own weight, an
/// end moment or an axial load, settled by global damping and compared with its equilibrium.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "app/model_builder.hpp"
#include "verification/beam_suite.hpp"
#include "verification/reissner_elastica.hpp"

namespace fiberdem::verification::beam_suite {

namespace {

constexpr const char* kShearNote =
    "the bonds are shear flexible (k_s = G A/l), so the chain converges to a Timoshenko beam "
    "with shear coefficient 1, whose shear deflection is 2e-4 to 3e-4 of the bending one; "
    "without it the tip-load case's order 20->40 would drop to 1.5 (the note column gives the "
    "error against Euler-Bernoulli alone).";

struct StaticLoad {
  Vector3 force{0.0, 0.0, 0.0};   // at the tip, ramped
  Vector3 moment{0.0, 0.0, 0.0};  // at the tip, ramped
  Vector3 gravity{0.0, 0.0, 0.0};
  double zeta = 1.0;    // global damping, fraction of critical for mode 1
  bool planar = false;  // keep the fiber in the x-y plane (Motion::planar about z)
};

struct StaticRun {
  SimulationResult result;
  FiberRecord fiber;  ///< the fiber's layout (joints: element_end() in each body frame)
  Vec3 tip = Vec3::Zero();
  double speed = kNaN;  // tip speed / (L omega_1) at the end
  double drift = kNaN;  // max |tip(t) - tip(t_end)| / L over the last T_1
};

StaticRun run_static(const Beam& beam, int n, const std::string& method, const StaticLoad& load) {
  CaseSpec spec = base_spec(beam, n, method);
  spec.materials.begin()->second.bond_damping = kStaticBondDamping;
  spec.run.duration = kStaticPeriods * beam.T1;
  spec.run.output_interval = beam.T1 / 20.0;
  spec.run.global_damping = 2.0 * load.zeta * beam.omega1;
  spec.run.gravity = load.gravity;
  if (to_vec3(load.force).squaredNorm() > 0.0 || to_vec3(load.moment).squaredNorm() > 0.0) {
    LoadSpec l;
    l.fiber = 0;
    l.at = LoadPoint::end;
    l.force = load.force;
    l.moment = load.moment;
    l.ramp = kRampPeriods * beam.T1;
    spec.loads.push_back(l);
  }
  BuiltModel model = build_model(spec);
  if (load.planar)
    for (std::size_t b = 0; b < model.system->body_count(); ++b)
      model.system->set_motion(static_cast<int>(b), Motion::planar, Vec3::UnitZ());
  StaticRun out;
  out.result = simulate(spec, model);
  const State& s = out.result.final_state;
  const FiberRecord& f = model.system->fibers().front();
  out.fiber = f;
  const auto b = static_cast<std::size_t>(f.tip_body());
  out.tip = model.system->fiber_tip(s, 0);
  const Vec3 arm = s.q[b] * f.tip_anchor();
  out.speed = (s.v[b] + s.w[b].cross(arm)).norm() / (kLength * beam.omega1);
  const std::size_t tx = out.result.column("fiber0.tip.x");
  out.drift = 0.0;
  for (const std::vector<double>& row : out.result.rows)
    if (row[0] >= out.result.final_time - beam.T1 * (1.0 + 1e-9))
      out.drift =
          std::max(out.drift, (Vec3(row[tx], row[tx + 1], row[tx + 2]) - out.tip).norm() / kLength);
  return out;
}

/// Settled: the tip moved less than 1e-6 L over the last T_1 (samples every T_1/20). The tip
/// speed is not the criterion: the default velocity tolerance (position atol times the highest
/// bond rate, ~2e-4 L omega_1) lets ARKode end with speeds up to ~3e-6 L omega_1 while the
/// position has long converged; it is given in the note.
Check settle_check(const RunKey& key, const StaticRun& run) {
  Check c = make_check(key, "settled: tip drift over last T_1 / L", run.drift, 0.0, run.drift,
                       kSettleTolerance);
  c.note = fmt::format("|v_tip|/(L w1) = {:.1e}", run.speed);
  return c;
}

/// The small-deflection check: tip deflection -y against `reference` (1 %), with the error
/// against Euler-Bernoulli bending alone in the note; returns the relative error.
double check_tip_deflection(Runner& runner, const RunKey& key, const StaticRun& run,
                            const Beam& beam, double bending, double reference) {
  const double value = -run.tip.y();
  const double error = (value - reference) / reference;
  Check c = make_check(key, "tip deflection [m]", value, reference, error, 0.01);
  c.note = fmt::format("EB only {:+.3e}", (value - bending) / bending);
  finish(runner, key, run.result, beam.T1, {c, settle_check(key, run)});
  return error;
}

/// Convergence orders (>= 1.5) and the error curve of a study over the element counts.
void add_convergence_study(Runner& runner, const std::string& name, const std::string& label,
                           const std::vector<Job>& jobs, const std::vector<double>& errors,
                           double param) {
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label, std::get<1>(k), std::get<2>(k), 0}, errs, 1.5,
               Criterion::value_at_least);
  runner.report().add_curve(convergence_curve(name, table, param));
}

/// x in (0, pi/2) with 3 (tan x - x) / x^3 = r: the exact tip-deflection amplification of a
/// clamped-free column under axial load P = (2 x / pi)^2 P_cr and a small lateral tip load.
double amplification_root(double r) {
  return bisect([r](double x) { return 3.0 * (std::tan(x) - x) - r * x * x * x; }, 1e-2,
                0.5 * kPi - 1e-12);
}

}  // namespace

void small_deflection_tip_load(const Grid& grid, Runner& runner) {
  const std::string name = "small_deflection_tip_load";
  const double alpha = grid.params.front();
  runner.report().add_note(
      name, fmt::format("Tip load P = alpha EI/L^2, alpha = {}, along -y. Quantity: tip deflection "
                        "-y_tip against P L^3/(3 EI) + P L/(G A): {} The chain's bending part "
                        "is P L^3/(3 EI) (1 + 1/(2 n^2)). Error = relative. Assert |error| <= 1 % "
                        "and order >= 1.5.",
                        trimmed(alpha), kShearNote));
  const std::vector<Job> jobs = cartesian(grid, {alpha});
  std::vector<double> errors(jobs.size(), kNaN);
  const std::string label = "alpha=" + trimmed(alpha);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = alpha * beam.EI / (kLength * kLength);
    StaticLoad load;
    load.force = {0.0, -P, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const double bending = ref::cantilever_tip_load_deflection(P, kLength, beam.EI);
    const double reference = bending + P * kLength / beam.GA;
    errors[i] = check_tip_deflection(runner, key_of(name, label, j), run, beam, bending, reference);
  });
  add_convergence_study(runner, name, label, jobs, errors, alpha);
}

void small_deflection_self_weight(const Grid& grid, Runner& runner) {
  const std::string name = "small_deflection_self_weight";
  const double gamma = grid.params.front();
  runner.report().add_note(
      name,
      fmt::format("Self weight g = gamma EI/(rho A L^3), gamma = {}, along -y (not ramped). "
                  "Reference: q L^4/(8 EI) with q = rho A g, plus m_cap g L^3/(3 EI) for the "
                  "half-sphere end cap m_cap = (2/3) pi r^3 rho that the fiber builder puts on the "
                  "tip element (it adds {:.2f} % to the deflection), plus the shear deflection "
                  "q L^2/(2 G A) + m_cap g L/(G A): {} Assert |error| <= 1 % and order >= 1.5.",
                  trimmed(gamma), 100.0 * 8.0 / 3.0 * cap_mass_ratio(), kShearNote));
  const std::vector<Job> jobs = cartesian(grid, {gamma});
  std::vector<double> errors(jobs.size(), kNaN);
  const std::string label = "gamma=" + trimmed(gamma);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double g = gamma * beam.EI / (beam.rho_A * std::pow(kLength, 3));
    StaticLoad load;
    load.gravity = {0.0, -g, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const double q = beam.rho_A * g, tip_weight = cap_mass() * g;
    const double bending = ref::cantilever_self_weight_deflection(q, kLength, beam.EI) +
                           ref::cantilever_tip_load_deflection(tip_weight, kLength, beam.EI);
    const double reference = bending + (0.5 * q * kLength + tip_weight) * kLength / beam.GA;
    errors[i] = check_tip_deflection(runner, key_of(name, label, j), run, beam, bending, reference);
  });
  add_convergence_study(runner, name, label, jobs, errors, gamma);
}

void large_deflection_tip_load(const Grid& grid, Runner& runner) {
  const std::string name = "large_deflection_tip_load";
  runner.report().add_note(
      name,
      "Dead tip load P = alpha EI/L^2 along -y. value / reference: tip y/L; error: "
      "|tip - tip_ref|/L (x and y). Asserted against the elastica "
      "(reference::elastica_dead_tip_load, inextensible and unshearable): error <= 1 % at "
      "n >= 20 (n = 10 reported). The chain's bonds are extensible and shear flexible, so it "
      "converges to the Reissner rod (reissner_elastica.hpp, axial compliance EI/(EA L^2) = "
      "r^2/(4 L^2), shear EI/(GA L^2) = 2 (1 + nu) r^2/(4 L^2)), which differs from the elastica "
      "by about 5e-4 L at alpha = 10; the convergence order (asserted >= 1.5 for alpha = 10) is "
      "measured against it. Against the elastica the order 20->40 falls to 1.3 at alpha = 10 "
      "(reported).");
  const Beam unit(1.0);  // the compliances do not depend on E_b
  const double axial = unit.EI / (unit.E * kPi * kRadius * kRadius * kLength * kLength);
  const double shear = unit.EI / (unit.GA * kLength * kLength);
  std::map<double, std::pair<ref::PlanarTip, ref::PlanarTip>> tips;
  for (double alpha : grid.params)
    tips[alpha] = {ref::elastica_dead_tip_load(alpha), reissner_dead_tip_load(alpha, axial, shear)};
  auto label = [](double alpha) { return "alpha=" + trimmed(alpha); };
  const std::vector<Job> jobs = cartesian(grid, grid.params);
  std::vector<double> errors(jobs.size(), kNaN), rod_errors(jobs.size(), kNaN);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = j.param * beam.EI / (kLength * kLength);
    StaticLoad load;
    load.force = {0.0, -P, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const auto& [elastica, rod] = tips.at(j.param);
    const double x = run.tip.x() / kLength, y = run.tip.y() / kLength;
    errors[i] = std::hypot(x - elastica.x, y - elastica.y);
    rod_errors[i] = std::hypot(x - rod.x, y - rod.y);
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1,
           {make_check(key, "tip y/L vs elastica", y, elastica.y, errors[i], 0.01,
                       j.n >= 20 ? Criterion::error_at_most : Criterion::report_only),
            make_check(key, "tip y/L vs Reissner rod", y, rod.y, rod_errors[i], 0.01,
                       Criterion::report_only),
            settle_check(key, run)});
  });
  const ErrorTable table = group_errors(jobs, errors), rod_table = group_errors(jobs, rod_errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5, Criterion::report_only, " vs elastica");
  for (const auto& [k, errs] : rod_table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5,
               std::get<0>(k) == 10.0 ? Criterion::value_at_least : Criterion::report_only,
               " vs Reissner rod");
  for (double alpha : grid.params)
    runner.report().add_curve(
        convergence_curve(name + ".alpha" + trimmed(alpha), rod_table, alpha));
}

void end_moment_circle(const Grid& grid, Runner& runner) {
  const std::string name = "end_moment_circle";
  runner.report().add_note(
      name,
      "Dead end moment M = m EI/L about +z, m = k pi up to the closed circle (m = 2 pi: the tip "
      "returns to the clamp), against the circular arc of radius EI/M. value / reference: tip "
      "y/L; error: max over the joints of |joint - arc point at its arc length| / L. Assert error "
      "<= 1 % at n >= 20 (n = 10 reported) and "
      "order >= 1.5. The fiber is kept in the x-y plane (Motion::planar): a moment of fixed "
      "direction is not conservative in 3D, and from about m = 1.55 pi the planar arc is "
      "dynamically unstable out of plane (round-off of 1e-19 m grows to O(L) within a few T_1, "
      "with zeta = 1 as with zeta = 8), so the unconstrained run never settles; m = 1.25 pi "
      "runs unconstrained too, as a 3D check that settles back to the plane.");
  const std::vector<Job> jobs = cartesian(grid, grid.params);
  std::vector<double> errors(jobs.size(), kNaN);
  auto label = [](double k) { return fmt::format("m={}pi", trimmed(k)); };
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double m = j.param * kPi;
    StaticLoad load;
    load.moment = {0.0, 0.0, m * beam.EI / kLength};
    load.planar = j.param > 1.3;  // beyond the out-of-plane stability limit (see the note)
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const ref::PlanarTip tip = ref::circular_arc_tip(m);
    // Error of the whole shape: every joint (element end) against the arc point at its arc
    // length. (The tip alone is exact at m = 2 pi: the chain's midpoint-rule sum closes.)
    const State& fs = run.result.final_state;
    errors[i] = 0.0;
    for (int e = 0; e < j.n; ++e) {
      const Vec3 joint = fs.x[e] + fs.q[e].normalized() * run.fiber.element_end(e);
      const ref::PlanarTip arc = ref::circular_arc_tip(m * (e + 1) / j.n);
      const double s_frac = double(e + 1) / j.n;  // arc_tip is nondimensional by its own length
      errors[i] = std::max(errors[i], std::hypot(joint.x() / kLength - s_frac * arc.x,
                                                 joint.y() / kLength - s_frac * arc.y));
    }
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1,
           {make_check(key, "tip y/L", run.tip.y() / kLength, tip.y, errors[i], 0.01,
                       j.n >= 20 ? Criterion::error_at_most : Criterion::report_only),
            settle_check(key, run)});
  });
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5, Criterion::value_at_least);
  for (double k : grid.params)
    runner.report().add_curve(convergence_curve(name + ".m" + trimmed(k) + "pi", table, k));
}

void euler_buckling(const Grid& grid, Runner& runner) {
  const std::string name = "euler_buckling";
  const double load_ratio = 0.5, alpha_H = 1e-4;
  runner.report().add_note(
      name,
      fmt::format("Clamped-free column: tiny lateral tip load H = {} EI/L^2 (-y) alone gives the "
                  "tip deflection d0, with the compressive dead load P = {} P_cr (-x) d1; the "
                  "Southwell (linear amplification) estimate P / (1 - d0/d1) is checked against "
                  "P_cr = pi^2 EI/(4 L^2) within 2 % at n >= 20 (n = 10 reported). For this "
                  "load case the continuum's own amplification is 3 (tan x - x)/x^3 with "
                  "x = (pi/2) sqrt(P/P_cr) (1.9863 at P = P_cr/2), not 1/(1 - P/P_cr), so the "
                  "Southwell estimate carries a +0.70 % model bias; the 'exact amplification' "
                  "row inverts the exact formula instead (pure discretisation error, asserted "
                  "within 1 % at n >= 20; its order and the curve are reported). "
                  "global_damping: zeta = 0.71.",
                  trimmed(alpha_H), trimmed(load_ratio)));
  const std::vector<Job> jobs = cartesian(grid, {0.0, load_ratio});
  std::vector<double> deflection(jobs.size(), kNaN);
  auto label = [](double p) {
    return p == 0.0 ? std::string("H only") : fmt::format("H+{}Pcr", trimmed(p));
  };
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = j.param * ref::euler_buckling_load_clamped_free(kLength, beam.EI);
    StaticLoad load;
    load.force = {-P, -alpha_H * beam.EI / (kLength * kLength), 0.0};
    load.zeta = std::sqrt(0.5);
    const StaticRun run = run_static(beam, j.n, j.method, load);
    if (!run.result.failed) deflection[i] = -run.tip.y();
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1, {settle_check(key, run)});
  });
  std::map<std::tuple<double, std::string, int>, std::pair<double, double>> pairs;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    auto& p = pairs[{jobs[i].E_b, jobs[i].method, jobs[i].n}];
    (jobs[i].param == 0.0 ? p.first : p.second) = deflection[i];
  }
  std::vector<Job> estimates;
  std::vector<double> errors;
  for (const auto& [k, d] : pairs) {
    const auto& [E_b, method, n] = k;
    const Beam beam(E_b);
    const double P_cr = ref::euler_buckling_load_clamped_free(kLength, beam.EI);
    const double P = load_ratio * P_cr;
    const double southwell = P / (1.0 - d.first / d.second);
    const double x = amplification_root(d.second / d.first);
    const double exact = P * std::pow(0.5 * kPi / x, 2);
    const Job job{E_b, method, n, load_ratio};
    const RunKey key = key_of(name, "P_cr", job);
    const Criterion crit = n >= 20 ? Criterion::error_at_most : Criterion::report_only;
    Check c = make_check(key, "P_cr Southwell [N]", southwell, P_cr, (southwell - P_cr) / P_cr,
                         0.02, crit);
    c.note = fmt::format("d1/d0 = {:.5f}", d.second / d.first);
    runner.report().add_check(c);
    runner.report().add_check(make_check(key, "P_cr exact amplification [N]", exact, P_cr,
                                         (exact - P_cr) / P_cr, 0.01, crit));
    estimates.push_back(job);
    errors.push_back((exact - P_cr) / P_cr);
  }
  const ErrorTable table = group_errors(estimates, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, "P_cr", std::get<1>(k), std::get<2>(k), 0}, errs, 1.5,
               Criterion::report_only, " (exact amplification)");
  runner.report().add_curve(convergence_curve(name, table, load_ratio));
}

}  // namespace fiberdem::verification::beam_suite
