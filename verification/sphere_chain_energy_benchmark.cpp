/// The sphere chain energy benchmark: a Newton's cradle of Hertz contacts, whose total energy
/// must come back after the event.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "verification/contact_suite.hpp"

namespace fiberdem::verification::contact_suite {

namespace {

constexpr double kEnergyTolerance = 1e-4;

/// explicit and imex step at the contact limit, without error control: their accuracy is set
/// by integrator.contact_fraction, not by tolerances.
bool fixed_contact_steps(const std::string& method) {
  return method == "explicit" || method == "imex";
}

}  // namespace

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

}  // namespace fiberdem::verification::contact_suite
