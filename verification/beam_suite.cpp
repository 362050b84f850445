#include "verification/beam_suite.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

namespace fiberdem::verification::beam_suite {

Beam::Beam(double E_b) : E(E_b), G(E_b / (2.0 * (1.0 + kPoisson))) {
  const double A = kPi * kRadius * kRadius;
  const double I = 0.25 * kPi * std::pow(kRadius, 4);
  EI = E * I;
  GA = G * A;
  rho_A = kDensity * A;
  rho_J = kDensity * 2.0 * I;
  omega1 = 2.0 * kPi * ref::bending_frequency(1, kLength, EI, rho_A);
  T1 = 2.0 * kPi / omega1;
}

double cap_mass() {
  return kDensity * 2.0 / 3.0 * kPi * std::pow(kRadius, 3);
}

double cap_mass_ratio() {
  return cap_mass() / (kDensity * kPi * kRadius * kRadius * kLength);
}

CaseSpec base_spec(const Beam& beam, int n, const std::string& method) {
  CaseSpec spec;
  spec.source = "fiberdem verify";
  MaterialSpec m;
  m.name = "fiber";
  m.density = kDensity;
  m.youngs_modulus = beam.E;
  m.poisson_ratio = kPoisson;
  m.bond_modulus = beam.E;
  spec.materials[m.name] = m;
  FiberSpec f;
  f.material = m.name;
  f.radius = kRadius;
  f.start = {0.0, 0.0, 0.0};
  f.end = {kLength, 0.0, 0.0};
  f.elements = n;
  f.clamp = Clamp::start;
  spec.fibers.push_back(f);
  spec.integrator.method = method;
  spec.integrator.rtol = kRtol;
  return spec;
}

std::vector<Job> cartesian(const Grid& g, const std::vector<double>& params) {
  std::vector<Job> jobs;
  for (double p : params)
    for (double E : g.moduli)
      for (const std::string& m : g.methods)
        for (int n : g.elements) jobs.push_back({E, m, n, p});
  // Longest first (explicit, then by n), so that the worker threads finish together.
  std::stable_sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) {
    return std::make_pair(a.method != "explicit", -a.n) <
           std::make_pair(b.method != "explicit", -b.n);
  });
  return jobs;
}

RunKey key_of(const std::string& benchmark, const std::string& label, const Job& j) {
  return {benchmark, label, j.E_b, j.method, j.n};
}

void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double T1,
            std::vector<Check> checks) {
  const bool ok = record_run(runner, key, r, T1, checks);
  std::string what = "done";
  if (!checks.empty())
    what = fmt::format("{} error {:.3e}", checks.front().quantity, checks.front().error);
  runner.progress(fmt::format("verify: {} {} E_b={} {} n={}: {} {} ({:.2f} s)", key.benchmark,
                              key.label, format_modulus(key.E_b), key.method, key.n, what,
                              checks.empty() ? ""
                              : ok           ? "pass"
                                             : "FAIL",
                              r.wall_time));
  for (Check& c : checks) runner.report().add_check(std::move(c));
}

void add_orders(Report& report, RunKey key, const std::map<int, double>& errors, double min_order,
                Criterion criterion, const std::string& suffix) {
  for (const auto& [n, e] : errors) {
    const auto fine = errors.find(2 * n);
    if (fine == errors.end()) continue;
    const double order = std::log2(std::abs(e) / std::abs(fine->second));
    key.n = 2 * n;
    report.add_check(make_check(key, fmt::format("order {}->{}{}", n, 2 * n, suffix), order, kNaN,
                                kNaN, min_order, criterion));
  }
}

ErrorTable group_errors(const std::vector<Job>& jobs, const std::vector<double>& errors) {
  ErrorTable t;
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (std::isfinite(errors[i]))
      t[{jobs[i].param, jobs[i].E_b, jobs[i].method}][jobs[i].n] = errors[i];
  return t;
}

Curve convergence_curve(const std::string& name, const ErrorTable& table, double param) {
  Curve c{fmt::format("{}.loglog", name), "n", {}, {}, {}};
  std::set<int> ns;
  for (const auto& [k, errs] : table)
    if (std::get<0>(k) == param)
      for (const auto& [n, e] : errs) ns.insert(n);
  c.x.assign(ns.begin(), ns.end());
  for (const auto& [k, errs] : table) {
    if (std::get<0>(k) != param) continue;
    c.series.push_back(fmt::format("E_b={} {}", format_modulus(std::get<1>(k)), std::get<2>(k)));
    std::vector<double> y;
    for (double n : c.x) {
      const auto it = errs.find(static_cast<int>(n));
      y.push_back(it == errs.end() ? kNaN : std::abs(it->second));
    }
    c.y.push_back(y);
  }
  // A second-order slope through the first point, for the eye.
  if (!c.y.empty() && !c.x.empty() && std::isfinite(c.y.front().front())) {
    c.series.push_back("n^-2");
    std::vector<double> y;
    for (double n : c.x) y.push_back(c.y.front().front() * std::pow(c.x.front() / n, 2));
    c.y.push_back(y);
  }
  return c;
}

}  // namespace fiberdem::verification::beam_suite
