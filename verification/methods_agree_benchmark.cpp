/// The methods_agree benchmark: the same impact with every integration method, against explicit
/// and, for the damped impact, against the converged damped-Hertz (Tsuji) answer.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "contact/hertz_mindlin.hpp"
#include "verification/contact_suite.hpp"

namespace fiberdem::verification::contact_suite {

namespace {

constexpr double kAgreeTolerance = 0.005;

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

}  // namespace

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

}  // namespace fiberdem::verification::contact_suite
