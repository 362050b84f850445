/// The oblique impact benchmark with friction (Chung & Ooi 2011, test 4): rebound velocities
/// and spin against rigid-body impulse theory in gross sliding, and the qualitative properties
/// of rolling and slip reversal (Maw, Barber & Fawcett 1976) at small incidence angles.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "verification/contact_suite.hpp"

namespace fiberdem::verification::contact_suite {

namespace {

constexpr double kImpulseTolerance = 0.01;  ///< gross-sliding rebound velocity and spin

struct ObliqueOutcome {
  double vt_in, vn_in, vt_out, vn_out, w_out;
};

ObliqueOutcome oblique_outcome(const Scenario& sc, const State& s) {
  const SphereSpec& sp = sc.spec.spheres[0];
  return {sp.velocity[0], -sp.velocity[2], s.v[0].x(), s.v[0].z(), s.w[0].y()};
}

}  // namespace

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

}  // namespace fiberdem::verification::contact_suite
